#include "dustdome/sequence/look.h"

#include "dustdome/base/check.h"
#include "dustdome/image/display.h"
#include "dustdome/sequence/exposure.h"

#include <glm/geometric.hpp>
#include <glm/gtc/quaternion.hpp>

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>

namespace dustdome::sequence {

std::vector<glm::dvec3> starDomeDirections(const scene::SceneState& state, const fisheye::DomemasterSpec& spec) {
    std::vector<glm::dvec3> out;
    const glm::dmat3 domeFromCamera = fisheye::domeFromCamera(spec);
    for (const scene::Star& star : state.stars) {
        const glm::dvec3 d = star.position - state.camera.position;
        if (!(glm::length(d) > 0)) continue;
        out.push_back(glm::normalize(domeFromCamera * (glm::conjugate(state.camera.orientation) * d)));
    }
    return out;
}

namespace {
double srgbDecode(double v) { return image::srgbToLinear(std::clamp(v, 0.0, 1.0)); }

// The q-quantile of `v` (reordered), nearest rank.
double quantile(std::vector<double>& v, double q) {
    const std::size_t k = std::min(v.size() - 1, std::size_t(q * double(v.size())));
    std::nth_element(v.begin(), v.begin() + std::ptrdiff_t(k), v.end());
    return v[k];
}

// Calls dome(x, y) for every pixel of the dome (coverage ≥ 0.5) and then, for those outside
// the stars' cores, measured(x, y, r, g, b, luminance) with the display-encoded channels and the
// display luminance: the one choice of pixels of every look measure.
template <class Dome, class Measured>
void forEachLookPixel(const image::Image& preview, const fisheye::DomemasterSpec& spec,
                      const std::vector<glm::dvec3>& starDirections, double starCoreDegrees, Dome&& dome,
                      Measured&& measured) {
    const auto r = preview.channelIndex("R"), g = preview.channelIndex("G"), b = preview.channelIndex("B");
    const auto a = preview.channelIndex("A");
    DD_CHECK(r && g && b && a);
    const double cosCore = std::cos(starCoreDegrees * std::numbers::pi / 180.0);
    for (int y = 0; y < preview.height; ++y)
        for (int x = 0; x < preview.width; ++x) {
            if (!(preview.at(x, y, *a) >= 0.5f)) continue;
            dome(x, y);
            // A rim pixel more than half covered can have its centre just past r = 1: it is dome,
            // but has no direction to test against the stars' cores, and is left out of the shares.
            const auto dir = fisheye::imageToDome(spec, {x + 0.5, y + 0.5});
            if (!dir) continue;
            bool core = false;
            for (const glm::dvec3& s : starDirections) core = core || glm::dot(*dir, s) >= cosCore;
            if (core) continue;
            const double cr = preview.at(x, y, *r), cg = preview.at(x, y, *g), cb = preview.at(x, y, *b);
            measured(x, y, cr, cg, cb, luminance709(srgbDecode(cr), srgbDecode(cg), srgbDecode(cb)));
        }
}
}  // namespace

LookMetrics measureLook(const image::Image& preview, const fisheye::DomemasterSpec& spec,
                        const std::vector<glm::dvec3>& starDirections, double starCoreDegrees) {
    const double fullCode = 1.0 - 0.5 / 255.0;  // rounds to 255 in 8 bits
    LookMetrics m;
    double counted = 0, bright = 0, clipped = 0;
    std::vector<double> visible;
    forEachLookPixel(
        preview, spec, starDirections, starCoreDegrees, [&](int, int) { m.domePixels += 1; },
        [&](int, int, double cr, double cg, double cb, double lum) {
            counted += 1;
            bright += lum >= k_lookBrightFraction;
            clipped += std::max({cr, cg, cb}) >= fullCode;
            if (lum >= k_lookVisible) visible.push_back(lum);
        });
    if (counted == 0) return m;
    m.brightFraction = bright / counted;
    m.clippedFraction = clipped / counted;
    m.visibleFraction = double(visible.size()) / counted;
    if (visible.size() >= 20) m.spreadDecades = std::log10(quantile(visible, 0.95) / quantile(visible, 0.05));
    return m;
}

ReddeningMetrics measureReddening(const image::Image& frame, const image::Image& thin, const image::Image& preview,
                                  const fisheye::DomemasterSpec& spec, const std::vector<glm::dvec3>& starDirections,
                                  double starCoreDegrees, image::Image* map) {
    DD_CHECK(frame.width == preview.width && frame.height == preview.height);
    DD_CHECK(thin.width == preview.width && thin.height == preview.height);
    const auto fr = frame.channelIndex("R"), fb = frame.channelIndex("B");
    const auto tr = thin.channelIndex("R"), tb = thin.channelIndex("B");
    DD_CHECK(fr && fb && tr && tb);
    ReddeningMetrics m;
    std::vector<double> excess;
    if (map) {
        *map = image::Image(preview.width, preview.height, {"Y"});
        for (float& v : map->pixels) v = std::numeric_limits<float>::quiet_NaN();
    }
    forEachLookPixel(
        preview, spec, starDirections, starCoreDegrees, [](int, int) {},
        [&](int x, int y, double, double, double, double lum) {
            if (lum < k_lookBrightFraction) return;
            const double r = frame.at(x, y, *fr), b = frame.at(x, y, *fb);
            const double r0 = thin.at(x, y, *tr), b0 = thin.at(x, y, *tb);
            if (!(r > 0 && b > 0 && r0 > 0 && b0 > 0)) return;
            excess.push_back(2.5 * std::log10((r / b) / (r0 / b0)));
            if (map) map->at(x, y, 0) = float(excess.back());
        });
    m.measured = double(excess.size());
    if (excess.empty()) return m;
    for (double e : excess) {
        m.reddened += e >= k_lookReddened;
        m.deeplyReddened += e >= k_lookDeeplyReddened;
    }
    m.reddened /= m.measured;
    m.deeplyReddened /= m.measured;
    m.medianExcess = quantile(excess, 0.5);
    m.p95Excess = quantile(excess, 0.95);
    return m;
}

}  // namespace dustdome::sequence
