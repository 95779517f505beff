#version 450 core
// Flat-coloured rectangles of the overlay (readout text, timeline bar), in window pixels with the
// origin at the top-left corner.
layout(location = 0) in vec2 a_position;
layout(location = 1) in vec4 a_color;
uniform vec2 u_windowSize;
out vec4 v_color;

void main() {
    v_color = a_color;
    const vec2 ndc = vec2(a_position.x / u_windowSize.x * 2.0 - 1.0,
                          1.0 - a_position.y / u_windowSize.y * 2.0);
    gl_Position = vec4(ndc, 0.0, 1.0);
}
