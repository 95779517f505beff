#version 450 core
// One triangle that covers the viewport; v_uv is (0, 0) at its lower-left corner and (1, 1) at
// its upper-right one.
out vec2 v_uv;

void main() {
    const vec2 corner = vec2(float((gl_VertexID << 1) & 2), float(gl_VertexID & 2));
    v_uv = corner;
    gl_Position = vec4(corner * 2.0 - 1.0, 0.0, 1.0);
}
