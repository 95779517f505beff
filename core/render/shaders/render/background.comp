#version 450
// The background seen through the dust (RenderScene::background), on the GPU so that a frame
// with one stays there (issue 19 item 5): every pixel of the view's region that has a ray gets
// gain · B(d) · T added to its radiance, B the equirectangular background in the ray's direction
// (march_shared.glsl backgroundCoordinate, bilinear: GL_LINEAR, REPEAT in u, CLAMP_TO_EDGE in v)
// and T the level-0 march's transmittance. After the multires combination, which it must not
// enter (it is not scattered light): compositeBackground's twin (cpu_renderer.cpp).
#include "render/march_shared.glsl"
#include "render/rays.glsl"

layout(local_size_x = 8, local_size_y = 8) in;
// The level-0 march's transmittance, region-sized (texel (0, 0) at the region's corner).
layout(rgba32f, binding = 2) uniform readonly image2D u_transmittance;
// The combined radiance, texel (0, 0) at the view's pixel u_radianceOrigin.
layout(rgba32f, binding = 3) uniform image2D u_radiance;
layout(binding = 0) uniform sampler2D u_background;  // rgb: the background's R, G, B

uniform mat3 u_rayBasis;       // as march.comp's
uniform vec4 u_rayParameters;
uniform ivec2 u_size;
uniform ivec4 u_region;        // x0, y0, x1, y1
uniform ivec2 u_radianceOrigin;
uniform float u_gain;          // RenderScene::backgroundGain

void main() {
    ivec2 texel = ivec2(gl_GlobalInvocationID.xy);
    ivec2 pixel = texel + u_region.xy;
    if (pixel.x >= u_region.z || pixel.y >= u_region.w) return;
    vec2 uv = 2.0 * (vec2(pixel) + 0.5) / vec2(u_size) - 1.0;
    vec3 local;
    if (!generateRay(uv, u_rayParameters, local)) return;
    vec3 b = textureLod(u_background, backgroundCoordinate(normalize(u_rayBasis * local)), 0.0).rgb;
    ivec2 at = pixel - u_radianceOrigin;
    vec4 radiance = imageLoad(u_radiance, at);
    imageStore(u_radiance, at, vec4(radiance.rgb + u_gain * b * imageLoad(u_transmittance, texel).rgb, radiance.a));
}
