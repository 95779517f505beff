#pragma once
// Dome guides for review (issue 20 item 8): the spring line (horizon), altitude circles every
// 15°, the front meridian, the compass points of the dome (F front, B back, L and R as a viewer
// at the centre facing front sees them) and the camera's forward direction (the tilt's sweet
// spot, a small cross), drawn on a display-referred domemaster with the projection of
// domemaster.h. For review images only (`still --guides` on its PNG): never drawn into an EXR.
#include "dustdome/fisheye/domemaster.h"
#include "dustdome/image/exr.h"

namespace dustdome::fisheye {

// Draws the guides into `display` (spec.size square, R, G, B or Y channels; values in [0, 1]),
// lines as light grey on top of the picture (max with the image: a line never darkens it).
void drawDomeGuides(image::Image& display, const DomemasterSpec& spec);

}  // namespace dustdome::fisheye
