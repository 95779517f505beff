#version 450
// Cube map → RGBA domemaster, the GPU twin of fisheye::resampleToDomemaster (resample.cpp):
// stratified n x n supersampling at the centres of the strata, each sample weighted by the rim
// coverage, bilinear seamless cube-map lookups (GL_TEXTURE_CUBE_MAP_SEAMLESS, GL 4.5 §8.13.1),
// premultiplied alpha, black with alpha 0 outside the circle. A sample whose lookup is not finite
// (a NaN or Inf texel in its bilinear footprint) contributes black, as on the CPU.
#include "fisheye/domemaster.glsl"

layout(local_size_x = 8, local_size_y = 8) in;
layout(binding = 0) uniform samplerCube u_cube;
// Row-major, top row first: pixel (x, y) at y * size + x, as image::Image stores RGBA.
layout(std430, binding = 1) writeonly buffer Domemaster { vec4 pixels[]; };

uniform int u_size;
uniform float u_halfFovRadians;
uniform float u_rimFeather;  // pixels
uniform int u_supersample;   // n: n x n samples per pixel

void main() {
    ivec2 xy = ivec2(gl_GlobalInvocationID.xy);
    if (xy.x >= u_size || xy.y >= u_size) return;
    float size = float(u_size);
    int n = u_supersample;
    vec4 sum = vec4(0.0);
    for (int b = 0; b < n; ++b)
        for (int a = 0; a < n; ++a) {
            vec2 p = vec2(xy) + (vec2(a, b) + 0.5) / float(n);
            float alpha = domeRimAlpha(p, size, u_rimFeather);
            if (alpha <= 0.0) continue;
            vec3 dir;
            if (!domeDirection(domeNormalizedPoint(p, size), u_halfFovRadians, dir)) continue;
            vec3 c = texture(u_cube, dir).rgb;
            c = mix(c, vec3(0.0), nonFinite(c));
            sum += alpha * vec4(c, 1.0);
        }
    pixels[xy.y * u_size + xy.x] = sum / float(n * n);
}
