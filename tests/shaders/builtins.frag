// Test shader (tests/test_gallivm.py): nothing to see, the vertex records are the point.
void main() { out_color = vec4(1.0); }
