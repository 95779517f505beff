#include "dustdome/image/display.h"

#include "dustdome/base/check.h"
#include "font5x7.h"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <vector>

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

namespace {
const std::array<std::uint8_t, 7>& glyphOf(char c) {
    // Lower-case letters other than the font's own are drawn as capitals.
    for (const detail::Glyph& g : detail::k_font5x7)
        if (g.c == c) return g.rows;
    const char upper = char(std::toupper(static_cast<unsigned char>(c)));
    for (const detail::Glyph& g : detail::k_font5x7)
        if (g.c == upper) return g.rows;
    return detail::k_boxGlyph;
}

std::vector<std::size_t> colorChannels(const Image& img) {
    std::vector<std::size_t> out;
    for (const char* name : {"R", "G", "B", "Y"})
        if (const auto c = img.channelIndex(name)) out.push_back(*c);
    return out;
}
}  // namespace

int textWidth(std::string_view text, int scale) {
    return text.empty() ? 0 : (int(text.size()) * 6 - 1) * scale;
}

void drawText(Image& img, int x, int y, std::string_view text, float value, int scale) {
    const std::vector<std::size_t> channels = colorChannels(img);
    for (std::size_t i = 0; i < text.size(); ++i) {
        const auto& rows = glyphOf(text[i]);
        const int gx = x + int(i) * 6 * scale;
        for (int row = 0; row < 7; ++row)
            for (int col = 0; col < 5; ++col) {
                if (!(rows[std::size_t(row)] & (0x10 >> col))) continue;
                for (int sy = 0; sy < scale; ++sy)
                    for (int sx = 0; sx < scale; ++sx) {
                        const int px = gx + col * scale + sx, py = y + row * scale + sy;
                        if (px < 0 || py < 0 || px >= img.width || py >= img.height) continue;
                        for (const std::size_t c : channels)
                            img.at(px, py, c) = std::max(img.at(px, py, c), value);
                    }
            }
    }
}

void drawCircle(Image& img, double cx, double cy, double r, float level) {
    const std::vector<std::size_t> channels = colorChannels(img);
    const int y0 = std::max(0, int(std::floor(cy - r - 1))), y1 = std::min(img.height, int(std::ceil(cy + r + 1)));
    const int x0 = std::max(0, int(std::floor(cx - r - 1))), x1 = std::min(img.width, int(std::ceil(cx + r + 1)));
    for (int y = y0; y < y1; ++y)
        for (int x = x0; x < x1; ++x) {
            const double d = std::hypot(x + 0.5 - cx, y + 0.5 - cy);
            const double coverage = 1.0 - std::abs(d - r);
            if (coverage <= 0) continue;
            const float v = level * float(coverage);
            for (const std::size_t c : channels) img.at(x, y, c) = std::max(img.at(x, y, c), v);
        }
}

}  // namespace dustdome::image
