#include "dustdome/color/processors.h"

#include "config_impl.h"
#include "dustdome/base/error.h"
#include "dustdome/base/suggest.h"

#include <OpenColorIO/OpenColorIO.h>
#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>
#include <vector>

namespace OCIO = OCIO_NAMESPACE;

namespace dustdome::color {

namespace {
using image::k_halfMax;

// OPTIMIZATION_LOSSLESS: the default (VERY_GOOD) enables OCIO's fast SSE approximations of
// log/exp/pow (OpenColorTypes.h, OPTIMIZATION_FAST_LOG_EXP_POW); previews are cheap next to
// ray-casting, so keep the transforms exact to float precision.
OCIO::ConstCPUProcessorRcPtr cpuProcessor(const OCIO::ConstProcessorRcPtr& p) {
    return p->getOptimizedCPUProcessor(OCIO::BIT_DEPTH_F32, OCIO::BIT_DEPTH_F32,
                                       OCIO::OPTIMIZATION_LOSSLESS);
}

std::string joined(const std::vector<std::string>& names) {
    std::string s;
    for (const std::string& n : names) s += (s.empty() ? "'" : ", '") + n + "'";
    return s;
}

struct RGBChannels {
    std::size_t r, g, b;
    std::optional<std::size_t> a;
};

RGBChannels rgbChannels(const image::Image& img, const char* what) {
    const auto r = img.channelIndex("R"), g = img.channelIndex("G"), b = img.channelIndex("B");
    if (!r || !g || !b) {
        std::string names;
        for (const auto& c : img.channels) names += (names.empty() ? "" : ",") + c;
        throw Error(std::string(what) + " needs R, G and B channels (the image has " +
                    (names.empty() ? std::string("none") : names) + ")");
    }
    return {*r, *g, *b, img.channelIndex("A")};
}

// Applies fn(rgbRow, alphaRow, width) to each row of img with the RGB (and A) channels
// gathered into contiguous buffers, then scatters them back. Rows run in parallel.
template <class F>
void forEachRow(image::Image& img, const RGBChannels& ch, F fn) {
    const std::size_t stride = img.channelCount();
    tbb::parallel_for(
        tbb::blocked_range<int>(0, img.height, 8), [&](const tbb::blocked_range<int>& rows) {
            std::vector<float> rgb(std::size_t(img.width) * 3), alpha(std::size_t(img.width), 1.0f);
            for (int y = rows.begin(); y < rows.end(); ++y) {
                float* row = img.pixels.data() + std::size_t(y) * std::size_t(img.width) * stride;
                for (int x = 0; x < img.width; ++x) {
                    const float* p = row + std::size_t(x) * stride;
                    rgb[3 * std::size_t(x) + 0] = p[ch.r];
                    rgb[3 * std::size_t(x) + 1] = p[ch.g];
                    rgb[3 * std::size_t(x) + 2] = p[ch.b];
                    if (ch.a) alpha[std::size_t(x)] = p[*ch.a];
                }
                fn(rgb.data(), alpha.data(), std::size_t(img.width));
                for (int x = 0; x < img.width; ++x) {
                    float* p = row + std::size_t(x) * stride;
                    p[ch.r] = rgb[3 * std::size_t(x) + 0];
                    p[ch.g] = rgb[3 * std::size_t(x) + 1];
                    p[ch.b] = rgb[3 * std::size_t(x) + 2];
                }
            }
        });
}

void sanitize(float* v, std::size_t n) {
    for (std::size_t i = 0; i < n; ++i) v[i] = finiteOrClamped(v[i]);
}

void applyProcessor(const OCIO::ConstCPUProcessorRcPtr& cpu, float* rgb, std::size_t count) {
    if (count == 0) return;
    OCIO::PackedImageDesc desc(rgb, long(count), 1, 3);
    cpu->apply(desc);
}
}  // namespace

float finiteOrClamped(float v) {
    if (std::isnan(v)) return 0.0f;
    if (std::isinf(v)) return v > 0 ? k_halfMax : -k_halfMax;
    return v;
}

std::optional<image::Chromaticities> knownChromaticities(std::string_view space) {
    // CIE 1931 xy of the primaries and white point.
    if (space == "ACES2065-1")  // SMPTE ST 2065-1:2012, AP0 and the ACES white
        return image::Chromaticities{
            {0.7347f, 0.2653f}, {0.0f, 1.0f}, {0.0001f, -0.0770f}, {0.32168f, 0.33767f}};
    if (space == "ACEScg")  // Academy S-2014-004, AP1 and the ACES white
        return image::Chromaticities{
            {0.713f, 0.293f}, {0.165f, 0.830f}, {0.128f, 0.044f}, {0.32168f, 0.33767f}};
    if (space == k_workingSpace)  // ITU-R BT.709-6 (the sRGB primaries), D65 white
        return image::Chromaticities{
            {0.64f, 0.33f}, {0.30f, 0.60f}, {0.15f, 0.06f}, {0.3127f, 0.3290f}};
    return std::nullopt;
}

// ---------------------------------------------------------------------------------------------

struct SceneLinearTransform::Impl {
    OCIO::ConstCPUProcessorRcPtr cpu;
    std::string space;
    float gain = 1.0f;
};

SceneLinearTransform::SceneLinearTransform(const ColorConfig& config, const SceneLinearOptions& o)
    : m_impl(std::make_unique<Impl>()) {
    const std::string from = config.colorSpace(o.workingSpace, "dustdome's working space");
    m_impl->space = config.colorSpace(o.space, "the EXR frames");
    if (!config.isSceneReferredColor(m_impl->space))
        throw Error(
            "the color space '" + m_impl->space + "' of the OCIO " + config.describe() +
            " cannot hold EXR frames: it is display-referred or data, and frames are scene-linear");
    if (!std::isfinite(o.exposureStops))
        throw Error("exposure must be finite (got " + std::to_string(o.exposureStops) + ")");
    m_impl->gain = float(std::exp2(o.exposureStops));
    try {
        m_impl->cpu =
            cpuProcessor(config.impl().config->getProcessor(from.c_str(), m_impl->space.c_str()));
    } catch (const OCIO::Exception& e) {
        throw Error("cannot convert '" + from + "' to '" + m_impl->space + "' with the OCIO " +
                    config.describe() + ": " + e.what());
    }
}

SceneLinearTransform::~SceneLinearTransform() = default;
SceneLinearTransform::SceneLinearTransform(SceneLinearTransform&&) noexcept = default;
SceneLinearTransform& SceneLinearTransform::operator=(SceneLinearTransform&&) noexcept = default;

void SceneLinearTransform::applyRGB(float* rgb, std::size_t count) const {
    for (std::size_t i = 0; i < 3 * count; ++i) rgb[i] = finiteOrClamped(rgb[i]) * m_impl->gain;
    applyProcessor(m_impl->cpu, rgb, count);
    sanitize(rgb, 3 * count);
}

void SceneLinearTransform::apply(image::Image& img) const {
    const RGBChannels ch = rgbChannels(img, "converting a frame to a scene-linear space");
    forEachRow(img, ch, [&](float* rgb, const float*, std::size_t n) { applyRGB(rgb, n); });
}

const std::string& SceneLinearTransform::space() const {
    return m_impl->space;
}
std::optional<image::Chromaticities> SceneLinearTransform::chromaticities() const {
    return knownChromaticities(m_impl->space);
}

// ---------------------------------------------------------------------------------------------

struct DisplayTransform::Impl {
    OCIO::ConstCPUProcessorRcPtr cpu;
    std::string display, view;
    float gain = 1.0f;
    bool premultiplied = true;
};

DisplayTransform::DisplayTransform(const ColorConfig& config, const DisplayOptions& o)
    : m_impl(std::make_unique<Impl>()) {
    const std::string from = config.colorSpace(o.workingSpace, "dustdome's working space");
    const std::vector<std::string> displays = config.displays();
    m_impl->display = o.display.empty() ? config.defaultDisplay() : o.display;
    if (std::find(displays.begin(), displays.end(), m_impl->display) == displays.end())
        throw Error("the OCIO " + config.describe() + " has no display '" + m_impl->display + "'" +
                    didYouMean(m_impl->display, displays) + " (displays: " + joined(displays) + ")");
    const std::vector<std::string> views = config.views(m_impl->display);
    m_impl->view = o.view.empty() ? config.defaultView(m_impl->display) : o.view;
    if (std::find(views.begin(), views.end(), m_impl->view) == views.end())
        throw Error("display '" + m_impl->display + "' of the OCIO " + config.describe() +
                    " has no view '" + m_impl->view + "'" + didYouMean(m_impl->view, views) +
                    " (views: " + joined(views) + ")");
    if (!std::isfinite(o.exposureStops))
        throw Error("exposure must be finite (got " + std::to_string(o.exposureStops) + ")");
    m_impl->gain = float(std::exp2(o.exposureStops));
    m_impl->premultiplied = o.premultipliedAlpha;
    try {
        auto t = OCIO::DisplayViewTransform::Create();
        t->setSrc(from.c_str());
        t->setDisplay(m_impl->display.c_str());
        t->setView(m_impl->view.c_str());
        m_impl->cpu = cpuProcessor(config.impl().config->getProcessor(t));
    } catch (const OCIO::Exception& e) {
        throw Error("cannot build the view '" + m_impl->view + "' of display '" + m_impl->display +
                    "' with the OCIO " + config.describe() + ": " + e.what());
    }
}

DisplayTransform::~DisplayTransform() = default;
DisplayTransform::DisplayTransform(DisplayTransform&&) noexcept = default;
DisplayTransform& DisplayTransform::operator=(DisplayTransform&&) noexcept = default;

void DisplayTransform::applyRGB(float* rgb, std::size_t count) const {
    for (std::size_t i = 0; i < 3 * count; ++i) rgb[i] = finiteOrClamped(rgb[i]) * m_impl->gain;
    applyProcessor(m_impl->cpu, rgb, count);
    sanitize(rgb, 3 * count);
}

void DisplayTransform::apply(image::Image& img) const {
    const RGBChannels ch = rgbChannels(img, "converting a frame for display");
    const bool unpremultiply = m_impl->premultiplied && ch.a;
    forEachRow(img, ch, [&](float* rgb, const float* alpha, std::size_t n) {
        if (unpremultiply)
            for (std::size_t i = 0; i < n; ++i) {
                // Alpha 0 (outside the dome circle) has no colour to recover; keep it as it is.
                const float a = finiteOrClamped(alpha[i]);
                if (a > 0.0f)
                    for (int c = 0; c < 3; ++c) rgb[3 * i + std::size_t(c)] /= a;
            }
        applyRGB(rgb, n);
    });
}

const std::string& DisplayTransform::display() const {
    return m_impl->display;
}
const std::string& DisplayTransform::view() const {
    return m_impl->view;
}

}  // namespace dustdome::color
