#pragma once
// Display-referred review images: what PNG, TIFF and JPEG previews hold besides the EXR delivery.
#include "dustdome/image/exr.h"

namespace dustdome::image {

// Makes a premultiplied image opaque over black: alpha becomes 1 and the colour stays, since
// Porter & Duff's "over" (Compositing Digital Images, SIGGRAPH 1984, table 1) of premultiplied
// colour C with alpha α on black is C + (1 − α)·0 = C. Done in the working space, before the
// display transform, so the dome's anti-aliased rim is blended in linear light. An image without
// an A channel is left as it is. PNG and JPEG previews are made this way (viewers show a
// transparent corner white, issue 22); EXR deliveries keep alpha 0 outside the circle.
void flattenOverBlack(Image& premultiplied);

// Sets the colour of `display` to exactly 0 wherever `frame` (the same size, premultiplied) has
// alpha 0: outside the dome circle there is no image. A display transform may map black a
// little above 0 (the built-in config's ACES view does, below half an 8-bit step), which the
// 8-bit dither would turn into specks in the corners. An image without A is left as it is.
void blackOutsideCoverage(Image& display, const Image& frame);

}  // namespace dustdome::image
