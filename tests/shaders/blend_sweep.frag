// Test shader (tests/blendsweep.py): red = the pixel's column / 255, alpha = its row / 255, green = 1 - red,
// so that the blend of a 256 x 256 quad meets every (value, alpha) pair of UNORM8 once, in red and green.
void main() {
    float column = floor(gl_FragCoord.x);
    float row = floor(gl_FragCoord.y);
    out_color = vec4(column / 255.0, (255.0 - column) / 255.0, 0.0, row / 255.0);
}
