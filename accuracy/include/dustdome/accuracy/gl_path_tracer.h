#pragma once
// The reference's camera paths ported to an OpenGL compute shader
// (accuracy/shaders/accuracy/path_trace.comp), to measure whether a GPU reference pays
// (issue #21 item 8): renderReference's estimator (path_tracer.h) as it was when measured, with
// the stars' light by next-event estimation at tentative collisions (the CPU's now samples each
// segment's line, uniform and equiangular), in single precision, with its own random numbers,
// for dust and point stars with a Henyey-Greenstein phase function. An unbiased estimator of the
// same image, which is what its test checks.
// `quality: reference` keeps the CPU path tracer; docs/performance.md "The reference on the GL"
// gives the measurement behind that choice (`dustdome bench reference-gl`).
#include "dustdome/accuracy/path_tracer.h"
#include "dustdome/optics/phase_function.h"
#include "dustdome/render/render_scene.h"
#include "dustdome/render/view.h"

namespace dustdome::accuracy {

// As renderReference, on the current OpenGL 4.5 context: radiance and standard error per pixel
// of view.region (zero outside it), stats.paths and stats.seconds (dispatches and glFinish,
// without the shader's compilation). Scenes with emission, a background, or more than 8 stars
// are refused (dustdome::Error), as the port does not implement them; so are settings.maxScatterings
// and samplesPerPixel outside what renderReference accepts.
ReferenceImage renderReferenceGl(const render::RenderScene& scene, const optics::HenyeyGreenstein& phase,
                                 const render::View& view, const ReferenceSettings& settings);

}  // namespace dustdome::accuracy
