#include "dustdome/image/display.h"

#include "dustdome/base/check.h"

namespace dustdome::image {

void flattenOverBlack(Image& img) {
    const auto a = img.channelIndex("A");
    if (!a) return;
    const std::size_t n = std::size_t(img.width) * std::size_t(img.height);
    for (std::size_t i = 0; i < n; ++i) img.pixels[i * img.channelCount() + *a] = 1.0f;
}

void blackOutsideCoverage(Image& display, const Image& frame) {
    const auto a = frame.channelIndex("A");
    if (!a) return;
    DD_CHECK(display.width == frame.width && display.height == frame.height);
    const auto ad = display.channelIndex("A");
    for (int y = 0; y < frame.height; ++y)
        for (int x = 0; x < frame.width; ++x) {
            if (frame.at(x, y, *a) != 0.0f) continue;
            for (std::size_t c = 0; c < display.channelCount(); ++c)
                if (c != ad) display.at(x, y, c) = 0.0f;
        }
}

}  // namespace dustdome::image
