#include "dustdome/sequence/exposure.h"

#include "dustdome/base/check.h"
#include "dustdome/base/hash.h"
#include "dustdome/color/processors.h"
#include "dustdome/scene/scene_json.h"
#include "dustdome/sequence/frames.h"
#include "dustdome/timeline/show.h"

#include <algorithm>
#include <cmath>

namespace dustdome::sequence {

MeterReading meterImage(const image::Image& frame, double brightTarget) {
    const auto r = frame.channelIndex("R"), g = frame.channelIndex("G"), b = frame.channelIndex("B");
    const auto a = frame.channelIndex("A");
    DD_CHECK(r && g && b);
    std::vector<double> lum;
    lum.reserve(std::size_t(frame.width) * std::size_t(frame.height));
    for (int y = 0; y < frame.height; ++y)
        for (int x = 0; x < frame.width; ++x) {
            const double alpha = a ? double(frame.at(x, y, *a)) : 1.0;
            if (!(alpha >= 0.5)) continue;  // outside the dome
            const double v = luminance709(frame.at(x, y, *r), frame.at(x, y, *g), frame.at(x, y, *b)) / alpha;
            lum.push_back(std::isfinite(v) ? std::max(v, 0.0) : 0.0);
        }
    MeterReading m;
    if (lum.empty()) return m;
    std::vector<double> sorted = lum;
    const std::size_t k = std::min(lum.size() - 1, std::size_t(std::floor(k_meterBrightPercentile * double(lum.size()))));
    std::nth_element(sorted.begin(), sorted.begin() + std::ptrdiff_t(k), sorted.end());
    m.bright = sorted[k];
    if (!(m.bright > 0)) return m;
    const double floor = m.bright * std::pow(10.0, -k_meterDecades);
    double sumLog = 0;
    std::size_t count = 0;
    for (double v : lum)
        if (v >= floor) {
            sumLog += std::log(v);
            ++count;
        }
    m.empty = false;
    m.logAverage = std::exp(sumLog / double(count));  // Reinhard et al. 2002 eq. 1
    m.nebulaFraction = double(count) / double(lum.size());
    m.keyStops = std::log2(k_meterKey / m.logAverage);
    m.whiteStops = std::log2(brightTarget / m.bright);
    m.stops = std::min(m.keyStops, m.whiteStops);
    return m;
}

double displayLevel(const color::ColorConfig& config, const scene::SceneState& state, double level) {
    // Greys 2^(k/8) from 2^-10 to 2^25, through the view with no exposure.
    constexpr int lo = -80, hi = 200;
    image::Image ramp(hi - lo + 1, 1, {"R", "G", "B"});
    for (int k = lo; k <= hi; ++k)
        for (std::size_t c = 0; c < 3; ++c) ramp.at(k - lo, 0, c) = float(std::exp2(k / 8.0));
    color::DisplayOptions o = previewColorOptions(state);
    o.exposureStops = 0;
    o.premultipliedAlpha = false;
    color::DisplayTransform(config, o).apply(ramp);
    for (int k = lo; k <= hi; ++k) {
        const float v = std::min({ramp.at(k - lo, 0, 0), ramp.at(k - lo, 0, 1), ramp.at(k - lo, 0, 2)});
        if (v >= float(level)) return std::exp2(k / 8.0);
    }
    return 1.0;
}

std::vector<MeterSample> meterSamples(const timeline::Show& show, std::int64_t frame) {
    // A grid anchored at frame 0 and a window not cut by the show's range (the scene holds before
    // its first key and after its last): a frame's samples do not move when frame_start or
    // frame_end do.
    const double fps = show.info().fps;
    const std::int64_t step = std::max<std::int64_t>(1, std::llround(k_meterSampleSeconds * fps));
    const double sigma = k_meterSmoothingSeconds * fps;  // frames
    const auto half = std::int64_t(std::ceil(3.0 * sigma));
    const std::int64_t lo = frame - half, hi = frame + half;
    // The first multiple of step at or after lo (floor division for negative frames).
    const std::int64_t q = lo / step - (lo % step != 0 && lo < 0 ? 1 : 0);
    std::int64_t s = q * step;
    if (s < lo) s += step;
    std::vector<MeterSample> samples;
    for (; s <= hi; s += step) {
        const double d = double(s - frame) / sigma;
        samples.push_back({s, std::exp(-0.5 * d * d)});
    }
    DD_CHECK(!samples.empty());  // the window spans 2·half ≥ step frames
    return samples;
}

namespace {

// The state as the meter renders it: what the meter's frame does not depend on set to fixed
// values, so that equal keys mean equal meter frames.
scene::SceneState meterState(scene::SceneState s) {
    s.time = {};  // what the time changes is in the evaluated values
    s.camera.exposure = 0;
    s.camera.metering = scene::Metering::Off;
    s.camera.meteredExposure = 0;
    s.camera.meteringWindow = 0;
    s.background = {};
    s.dome.size = k_meterSize;
    s.quality = scene::QualityPreset::Draft;
    scene::Output output;
    output.ocioDisplay = s.output.ocioDisplay;  // the display and view set the white
    output.ocioView = s.output.ocioView;
    s.output = output;
    return s;
}

std::uint64_t meterKey(const scene::SceneState& meterState) { return frameStateHash(scene::toJson(meterState)); }

// A frame's samples with the states the meter renders for them and their keys, each evaluated
// once for both the reading and the window's hash.
struct WindowSample {
    MeterSample sample;
    scene::SceneState state;  // meterState of the show at sample.frame
    std::uint64_t key;
};
std::vector<WindowSample> windowSamples(const timeline::Show& show, std::int64_t frame) {
    std::vector<WindowSample> out;
    for (const MeterSample& m : meterSamples(show, frame)) {
        scene::SceneState s = meterState(show.evaluateFrame(m.frame));
        const std::uint64_t key = meterKey(s);
        out.push_back({m, std::move(s), key});
    }
    return out;
}
std::uint64_t windowHash(const std::vector<WindowSample>& samples) {
    StableHash h;
    for (const WindowSample& w : samples) h.add(w.sample.frame).add(w.sample.weight).add(w.key);
    return h.value();
}

}  // namespace

std::uint64_t meteringWindow(const timeline::Show& show, std::int64_t frame) {
    return windowHash(windowSamples(show, frame));
}

MeterReading ExposureMeter::read(const scene::SceneState& state) {
    const scene::SceneState s = meterState(state);
    return readMeterState(s, meterKey(s));
}

MeterReading ExposureMeter::readMeterState(const scene::SceneState& s, std::uint64_t key) {
    if (auto it = m_readings.find(key); it != m_readings.end()) return it->second;
    FrameRequest request;
    request.view = FrameView::Dome;
    request.drawStars = false;
    request.drawBackground = false;
    request.domeSize = k_meterSize;
    request.quality = scene::QualityPreset::Draft;
    const image::Image frame = m_renderer.render(s, request);
    ++m_rendered;
    const std::string view = s.output.ocioDisplay + "\n" + s.output.ocioView;
    auto target = m_target.find(view);
    if (target == m_target.end())
        target = m_target.emplace(view, displayLevel(m_renderer.colorConfig(), s, k_meterBrightDisplay)).first;
    return m_readings[key] = meterImage(frame, target->second);
}

void ExposureMeter::meter(const timeline::Show& show, scene::SceneState& state) {
    if (state.camera.metering != scene::Metering::Auto) return;
    double sum = 0, weights = 0;
    const std::vector<WindowSample> samples = windowSamples(show, state.time.frame);
    for (const WindowSample& w : samples) {
        const MeterReading r = readMeterState(w.state, w.key);
        if (r.empty) continue;
        sum += w.sample.weight * r.stops;
        weights += w.sample.weight;
    }
    state.camera.meteredExposure = weights > 0 ? sum / weights : 0.0;
    state.camera.meteringWindow = windowHash(samples);
}

}  // namespace dustdome::sequence
