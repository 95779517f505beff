#version 450
// Deliberately broken: line 7 uses an undeclared name. The test expects the error to name
// core/gl/tests/shaders/broken.comp:7.
layout(local_size_x = 1) in;
layout(std430, binding = 0) buffer Out { float v[]; };
void main() {
    v[0] = undeclared_name;
}
