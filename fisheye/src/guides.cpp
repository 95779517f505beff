#include "dustdome/fisheye/guides.h"

#include "dustdome/base/check.h"
#include "dustdome/image/display.h"

#include <cmath>
#include <numbers>
#include <string>

namespace dustdome::fisheye {
namespace {

constexpr double k_degree = std::numbers::pi / 180.0;
constexpr float k_horizonLevel = 0.8f, k_lineLevel = 0.45f;

// The dome-space direction at elevation `elevationDeg` above the spring line and azimuth
// `azimuthDeg` clockwise from the front seen from inside (0 front, 90 right, 180 back, 270
// left): dome space has x to the right, y to the zenith, -z to the front (domemaster.h).
glm::dvec3 domeDirectionAt(double elevationDeg, double azimuthDeg) {
    const double e = elevationDeg * k_degree, a = azimuthDeg * k_degree;
    return {std::cos(e) * std::sin(a), std::sin(e), -std::cos(e) * std::cos(a)};
}

void plot(image::Image& img, glm::dvec2 p, float level) {
    const int x = int(std::floor(p.x)), y = int(std::floor(p.y));
    if (x < 0 || y < 0 || x >= img.width || y >= img.height) return;
    for (std::size_t c = 0; c < img.channelCount(); ++c)
        if (img.channels[c] != "A") img.at(x, y, c) = std::max(img.at(x, y, c), level);
}

}  // namespace

void drawDomeGuides(image::Image& img, const DomemasterSpec& spec) {
    DD_CHECK(img.width == spec.size && img.height == spec.size);
    const glm::dvec2 centre(0.5 * spec.size, 0.5 * spec.size);
    // Altitude circles: every 15° that the field of view reaches, the spring line brighter. A
    // circle of constant elevation is a circle about the image centre (the zenith); its radius
    // is where the front meridian meets it.
    for (int elevation = 75; elevation >= -75; elevation -= 15) {
        const auto p = domeToImage(spec, domeDirectionAt(elevation, 0));
        if (!p) continue;
        const double r = glm::length(*p - centre);
        image::drawCircle(img, centre.x, centre.y, std::min(r, 0.5 * spec.size - 0.5),
                          elevation == 0 ? k_horizonLevel : k_lineLevel);
    }
    // The front meridian, from the zenith down to the lowest elevation in view, a point per
    // quarter pixel of arc (the mapping is equidistant: size/FOV pixels per degree at most).
    const double stepDeg = 0.25 * spec.fovDegrees / spec.size;
    for (double e = 90.0; e >= -90.0; e -= stepDeg)
        if (const auto p = domeToImage(spec, domeDirectionAt(e, 0))) plot(img, *p, k_lineLevel);
    // The compass points inside the spring line (or the rim when the view ends above it), and
    // the camera's forward direction, which appears on the front meridian at the tilt.
    const int scale = std::max(1, spec.size / 512);
    const double inset = (image::k_textHeight * scale) * 0.5 + 3 * scale;
    const char* names[] = {"F", "R", "B", "L"};
    for (int i = 0; i < 4; ++i) {
        const auto rim = domeToImage(spec, domeDirectionAt(0, 90.0 * i));
        const glm::dvec2 onRim = rim ? *rim : centre + (0.5 * spec.size) * glm::normalize(
                                                  glm::dvec2(std::sin(90.0 * i * k_degree),
                                                             std::cos(90.0 * i * k_degree)));
        const glm::dvec2 d = glm::normalize(onRim - centre);
        const glm::dvec2 at = onRim - (inset + 2.0 * scale) * d;
        image::drawText(img, int(std::lround(at.x - 0.5 * image::textWidth(names[i], scale))),
                        int(std::lround(at.y - 0.5 * image::k_textHeight * scale)), names[i],
                        k_horizonLevel, scale);
    }
    if (const auto p = domeToImage(spec, domeDirectionAt(spec.tiltDegrees, 0))) {
        const double arm = 4.0 * scale;
        for (double t = -arm; t <= arm; t += 0.25) {
            plot(img, *p + glm::dvec2(t, 0), k_horizonLevel);
            plot(img, *p + glm::dvec2(0, t), k_horizonLevel);
        }
    }
}

}  // namespace dustdome::fisheye
