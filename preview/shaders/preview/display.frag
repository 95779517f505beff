#version 450 core
// The preview's display: the frame (scene-linear working space, premultiplied alpha) through the
// OCIO view transform, as color::DisplayTransform does on the CPU for the batch PNG previews
// (core/color/include/dustdome/color/processors.h): non-finite values made finite, colour divided
// by alpha where alpha > 0, the exposure gain, then the display/view. OCIODisplay is OCIO's
// generated GLSL (OCIO 2.1 GpuShaderDesc), appended to this file when the program is built.
layout(binding = 0) uniform sampler2D u_image;  // row 0 is the top row
uniform float u_gain;                           // 2^exposure

in vec2 v_uv;
out vec4 o_color;

vec4 OCIODisplay(vec4 inPixel);

// NaN -> 0, +-Inf -> +-65504, the largest half float (color::finiteOrClamped).
float finiteOrClamped(float v) {
    if (isnan(v)) return 0.0;
    if (isinf(v)) return v > 0.0 ? 65504.0 : -65504.0;
    return v;
}

void main() {
    const vec4 c = texture(u_image, vec2(v_uv.x, 1.0 - v_uv.y));
    const float a = finiteOrClamped(c.a);
    vec3 rgb = c.rgb;
    if (a > 0.0) rgb /= a;
    rgb = vec3(finiteOrClamped(rgb.r), finiteOrClamped(rgb.g), finiteOrClamped(rgb.b)) * u_gain;
    const vec4 display = OCIODisplay(vec4(rgb, 1.0));
    // The CPU processor's output passes the same rule (a view can make extreme inputs NaN).
    const vec3 finite = vec3(finiteOrClamped(display.r), finiteOrClamped(display.g),
                             finiteOrClamped(display.b));
    o_color = vec4(clamp(finite, 0.0, 1.0), 1.0);
}
