// The object-space multiple scattering's moments as the march (march.comp, HAS_MULTIPLE) and the
// lit volume's bake (bake.comp) read them: one definition of the textures and of the source per
// unit of dust toward the camera (render/multiple_scattering.h; march_shared.glsl's
// multipleScatteringSource, which the CPU twin uses too).
#ifndef DUSTDOME_RENDER_MULTIPLE_SOURCE
#define DUSTDOME_RENDER_MULTIPLE_SOURCE
#include "render/march_shared.glsl"

// The moments per channel R, V, B: rgb φ1, a φ0, on their own grid's box.
layout(binding = 7) uniform sampler3D u_multipleR;
layout(binding = 8) uniform sampler3D u_multipleV;
layout(binding = 9) uniform sampler3D u_multipleB;
uniform vec3 u_multipleBoxOrigin;  // camera-relative
uniform vec3 u_multipleInvBoxSize;
uniform float u_multipleG;         // the phase function's mean cosine

// m_c at the camera-relative x toward the unit direction towardCamera: the source is
// j_c = k_c σ m_c (multipleScatteringSource).
vec3 multipleSource(vec3 x, vec3 towardCamera) {
    vec3 muvw = (x - u_multipleBoxOrigin) * u_multipleInvBoxSize;
    vec4 mR = textureLod(u_multipleR, muvw, 0.0), mV = textureLod(u_multipleV, muvw, 0.0),
         mB = textureLod(u_multipleB, muvw, 0.0);
    return vec3(multipleScatteringSource(mR.a, mR.rgb, towardCamera, u_multipleG),
                multipleScatteringSource(mV.a, mV.rgb, towardCamera, u_multipleG),
                multipleScatteringSource(mB.a, mB.rgb, towardCamera, u_multipleG));
}
#endif
