// renderer calibrate's shader-math probe: the vertex records are the point.
void main() { out_color = vec4(1.0); }
