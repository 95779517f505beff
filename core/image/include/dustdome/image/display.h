#pragma once
// Display-referred review images: what PNG, TIFF and JPEG previews hold besides the EXR delivery.
#include "dustdome/image/exr.h"

#include <cmath>
#include <string_view>

namespace dustdome::image {

// The sRGB EOTF (IEC 61966-2-1): a display-encoded value in [0, 1] to linear light (8/16-bit
// backgrounds are read through it; `dustdome look` measures previews with it).
inline double srgbToLinear(double v) {
    return v <= 0.04045 ? v / 12.92 : std::pow((v + 0.055) / 1.055, 2.4);
}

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

// ---- Review overlays (contact sheets, guides): never drawn into a delivered EXR ----

// Text in a 5 × 7 pixel font (after the HD44780 character ROM's glyphs), a one-pixel gap
// between glyphs, each font pixel `scale` × `scale` pixels, top-left corner at (x, y), clipped
// to the image: the R, G, B (or Y) values of the glyphs' pixels become max(value, what was
// there), so text shows on black and never darkens a picture. It has the
// digits, the letters and . : - + / ° and space; any other character is drawn as a box.
void drawText(Image& img, int x, int y, std::string_view text, float value, int scale = 1);
int textWidth(std::string_view text, int scale = 1);  // pixels, without the trailing gap
inline constexpr int k_textHeight = 7;                // pixels at scale 1

// A circle of one pixel's width, centre (cx, cy) and radius r in pixel units (pixel centres at
// i + 0.5), anti-aliased by its coverage 1 − |d − r| (d the pixel centre's distance from the
// centre): each colour value becomes max(value, level · coverage), so the line shows on black
// and never darkens the image.
void drawCircle(Image& img, double cx, double cy, double r, float level);

}  // namespace dustdome::image
