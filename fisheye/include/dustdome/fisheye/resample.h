#pragma once
// Cube map to domemaster on the CPU: the reference path the tests trust (the GPU resampler is
// compared against it).
#include "dustdome/fisheye/cube.h"
#include "dustdome/fisheye/domemaster.h"
#include "dustdome/image/exr.h"

namespace dustdome::fisheye {

struct ResampleOptions {
    // Stratified supersampling: n x n samples per pixel at the centres of an n x n grid of
    // strata, so that the face texels (up to twice as dense as the master's pixels near the rim)
    // do not alias.
    int supersample = 2;
};

// An RGBA domemaster (premultiplied alpha, as EXR expects): channels R, G, B from the cube map's
// first three channels, A the coverage of the circle (with the rim feather). Pixels outside the
// circle are 0 in every channel. A sample whose bilinear lookup is not finite (a NaN or Inf texel
// in its footprint) contributes black to that channel: the output is always finite.
// Multithreaded over rows.
image::Image resampleToDomemaster(const CubeMap& cube, const DomemasterSpec& spec,
                                  const ResampleOptions& options = {});

}  // namespace dustdome::fisheye
