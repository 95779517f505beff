#include "dustdome/sequence/frames.h"

#include "dustdome/base/atomic_file.h"
#include "dustdome/base/contained.h"
#include "dustdome/base/error.h"
#include "dustdome/base/hash.h"
#include "dustdome/base/version.h"
#include "dustdome/fisheye/domemaster.h"
#include "dustdome/image/jpeg.h"
#include "dustdome/image/png.h"
#include "dustdome/image/tiff.h"
#include "dustdome/render/scene_preparer.h"
#include "dustdome/scene/scene_json.h"
#include "dustdome/sequence/exposure.h"
#include "dustdome/timeline/show.h"
#include "dustdome/volumes/generator.h"
#include "dustdome/volumes/pyramid.h"
#include "dustdome/volumes/volume_io.h"

#include <ImfChannelList.h>
#include <ImfFrameBuffer.h>
#include <ImfHeader.h>
#include <ImfInputFile.h>
#include <ImfIntAttribute.h>
#include <ImfStringAttribute.h>
#include <ImfThreading.h>
#include <nlohmann/json.hpp>

#include <fcntl.h>
#include <sys/file.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cerrno>
#include <charconv>
#include <chrono>
#include <cinttypes>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <ctime>
#include <limits>
#include <map>
#include <optional>
#include <set>
#include <system_error>

namespace dustdome::sequence {
namespace fs = std::filesystem;

namespace {

std::string trim(std::string_view s) {
    while (!s.empty() && (s.front() == ' ' || s.front() == '\t')) s.remove_prefix(1);
    while (!s.empty() && (s.back() == ' ' || s.back() == '\t')) s.remove_suffix(1);
    return std::string(s);
}

bool parseInt(std::string_view s, std::int64_t& out) {
    if (s.empty()) return false;
    const char* end = s.data() + s.size();
    const auto [p, ec] = std::from_chars(s.data(), end, out);
    return ec == std::errc() && p == end;
}

std::string hex16(std::uint64_t v) {
    char buf[17];
    std::snprintf(buf, sizeof buf, "%016" PRIx64, v);
    return buf;
}

}  // namespace

std::vector<FrameRange> parseFrameRanges(std::string_view spec) {
    const std::string usage =
        " (expected frames like '12', '0-99', '0-9,20-29' or '0-599:60': integers, ranges A-B "
        "with A <= B, A-B:S for every S-th frame from A)";
    std::vector<FrameRange> out;
    if (trim(spec).empty()) throw Error("--frames is empty" + usage);
    std::size_t start = 0;
    while (start <= spec.size()) {
        std::size_t comma = spec.find(',', start);
        if (comma == std::string_view::npos) comma = spec.size();
        const std::string item = trim(spec.substr(start, comma - start));
        const std::string bad = "--frames '" + std::string(spec) + "': bad item '" + item + "'";
        if (item.empty()) throw Error(bad + usage);
        FrameRange r;
        std::string_view range = item;
        if (const std::size_t colon = item.find(':'); colon != std::string::npos) {
            if (!parseInt(trim(range.substr(colon + 1)), r.step) || r.step < 1)
                throw Error(bad + ": the step must be a whole number of frames, at least 1" + usage);
            range = range.substr(0, colon);
        }
        // The separating '-' is the first one after the first character (a leading '-' is a sign).
        const std::size_t dash = range.find('-', 1);
        if (dash == std::string::npos) {
            if (!parseInt(trim(range), r.first) || r.step != 1) throw Error(bad + usage);
            r.last = r.first;
        } else {
            if (!parseInt(trim(range.substr(0, dash)), r.first) ||
                !parseInt(trim(range.substr(dash + 1)), r.last))
                throw Error(bad + usage);
            if (r.last < r.first)
                throw Error(bad + ": the range ends before it starts" + usage);
        }
        out.push_back(r);
        start = comma + 1;
    }
    return out;
}

std::vector<FrameRange> rangesOf(const std::vector<std::int64_t>& sorted) {
    std::vector<FrameRange> out;
    for (const std::int64_t f : sorted) {
        if (!out.empty() && f <= out.back().last + 1)
            out.back().last = std::max(out.back().last, f);
        else
            out.push_back({f, f});
    }
    return out;
}

std::string toString(const std::vector<FrameRange>& ranges) {
    std::string s;
    for (const FrameRange& r : ranges) {
        if (!s.empty()) s += ',';
        s += std::to_string(r.first);
        if (r.last != r.first) s += "-" + std::to_string(r.last);
        if (r.step != 1) s += ":" + std::to_string(r.step);
    }
    return s;
}

std::vector<std::int64_t> selectFrames(const std::vector<FrameRange>& ranges,
                                       std::int64_t showFirst, std::int64_t showLast) {
    for (const FrameRange& r : ranges)
        if (r.first < showFirst || r.last > showLast)
            throw Error("--frames " + std::to_string(r.first) + "-" + std::to_string(r.last) +
                        " reaches outside the show's frames " + std::to_string(showFirst) + "-" +
                        std::to_string(showLast));
    // Merged and counted before any frame is listed: the ranges lie inside the show, whose
    // frames fit 31 bits (scene::k_maxFrame), so no count overflows. Stepped ranges are counted
    // whole (an overlap with others counts twice: the count can only be high).
    std::vector<FrameRange> merged, stepped;
    if (ranges.empty()) merged.push_back({showFirst, showLast});
    for (const FrameRange& r : ranges) (r.step == 1 ? merged : stepped).push_back(r);
    std::sort(merged.begin(), merged.end(),
              [](const FrameRange& a, const FrameRange& b) { return a.first < b.first; });
    std::vector<FrameRange> disjoint;
    for (const FrameRange& r : merged) {
        if (!disjoint.empty() && r.first <= disjoint.back().last + 1)
            disjoint.back().last = std::max(disjoint.back().last, r.last);
        else
            disjoint.push_back(r);
    }
    std::int64_t count = 0;
    for (const FrameRange& r : disjoint) count += r.last - r.first + 1;
    for (const FrameRange& r : stepped) count += (r.last - r.first) / r.step + 1;
    if (count > k_maxFramesPerRender)
        throw Error((ranges.empty()
                         ? "the show has " + std::to_string(count) + " frames (" +
                               std::to_string(showFirst) + "-" + std::to_string(showLast) + ")"
                         : "--frames " + toString(disjoint) + (stepped.empty() ? "" : ",") +
                               toString(stepped) + " selects " + std::to_string(count) + " frames") +
                    ", more than one render takes (" + std::to_string(k_maxFramesPerRender) +
                    "); render it in parts with --frames, or with dustdome farm");
    std::vector<std::int64_t> frames;
    frames.reserve(std::size_t(count));
    for (const FrameRange& r : stepped)
        for (std::int64_t f = r.first; f <= r.last; f += r.step) frames.push_back(f);
    for (const FrameRange& r : disjoint)
        for (std::int64_t f = r.first; f <= r.last; ++f) frames.push_back(f);
    if (!stepped.empty()) {
        std::sort(frames.begin(), frames.end());
        frames.erase(std::unique(frames.begin(), frames.end()), frames.end());
    }
    return frames;
}

fs::path SequenceLayout::frameFile(std::int64_t frame, scene::ImageFormat format) const {
    scene::Output o = output;
    o.pattern = pattern;
    return directory / scene::framePath(o, showName, frame, format);
}

std::vector<fs::path> SequenceLayout::frameFiles(std::int64_t frame) const {
    std::vector<fs::path> out;
    for (scene::ImageFormat f : formats) out.push_back(frameFile(frame, f));
    return out;
}

fs::path SequenceLayout::contactSheetFile() const { return directory / (showName + ".contact.png"); }

SequenceLayout sequenceLayout(const timeline::Show& show, const OutputSettings& settings) {
    const scene::SceneState state = show.evaluateFrame(show.firstFrame());
    SequenceLayout l;
    l.showName = show.info().name;
    l.output = state.output;
    l.directory = settings.directory.empty() ? fs::path(state.output.directory) : settings.directory;
    l.pattern = settings.pattern.empty() ? state.output.pattern : settings.pattern;
    std::string err = scene::checkFramePattern(l.pattern);
    if (err.empty()) {
        scene::Output o = l.output;
        o.pattern = l.pattern;
        err = scene::checkFramePath(o, l.showName);
    }
    if (!err.empty()) throw Error("--pattern '" + printable(l.pattern) + "' " + err);
    // The EXR master always; the previews the show's output.formats lists, or --format's (which
    // also set their depths), and a PNG for --png.
    auto has = [&](scene::ImageFormat f) {
        return std::find(l.formats.begin(), l.formats.end(), f) != l.formats.end();
    };
    l.formats = {scene::ImageFormat::Exr};
    if (settings.formats.empty()) {
        for (const scene::ImageFormat f : state.output.formats)
            if (!has(f)) l.formats.push_back(f);
    } else {
        for (const DeliveryFormat& d : settings.formats) {
            if (!has(d.format)) l.formats.push_back(d.format);
            switch (d.format) {
                case scene::ImageFormat::Exr:
                    l.output.exrPixelType =
                        d.bits == 32 ? scene::ExrPixelType::Float : scene::ExrPixelType::Half;
                    break;
                case scene::ImageFormat::Png:
                    l.output.pngBits = d.bits;
                    break;
                case scene::ImageFormat::Tiff:
                    l.output.tiffBits = d.bits;
                    break;
                case scene::ImageFormat::Jpeg:
                    break;
            }
        }
    }
    if (settings.floatExr) l.output.exrPixelType = scene::ExrPixelType::Float;
    if (settings.png && !has(scene::ImageFormat::Png)) l.formats.push_back(scene::ImageFormat::Png);
    return l;
}

namespace {
struct FormatName {
    const char* name;
    DeliveryFormat format;
};
constexpr FormatName k_formatNames[] = {
    {"exr", {scene::ImageFormat::Exr, 16}},   {"exr-float", {scene::ImageFormat::Exr, 32}},
    {"png", {scene::ImageFormat::Png, 8}},    {"png16", {scene::ImageFormat::Png, 16}},
    {"tiff", {scene::ImageFormat::Tiff, 8}},  {"tiff16", {scene::ImageFormat::Tiff, 16}},
    {"jpeg", {scene::ImageFormat::Jpeg, 8}},
};
}  // namespace

std::string namingPattern(std::string_view name) {
    if (name == "imersa") return "{show}_{frame:05d}.{ext}";
    throw Error("unknown naming '" + printable(name) + "' (known: imersa)");
}

std::vector<DeliveryFormat> parseDeliveryFormats(std::string_view spec) {
    std::string known;
    for (const FormatName& n : k_formatNames) known += (known.empty() ? "" : ", ") + std::string(n.name);
    std::vector<DeliveryFormat> out;
    std::size_t start = 0;
    while (start <= spec.size()) {
        std::size_t comma = spec.find(',', start);
        if (comma == std::string_view::npos) comma = spec.size();
        const std::string item = trim(spec.substr(start, comma - start));
        const FormatName* found = nullptr;
        for (const FormatName& n : k_formatNames)
            if (item == n.name) found = &n;
        if (!found)
            throw Error("--format '" + printable(spec) + "': unknown format '" + printable(item) +
                        "' (known: " + known + ")");
        for (const DeliveryFormat& d : out)
            if (d.format == found->format.format)
                throw Error("--format '" + printable(spec) + "': " +
                            std::string(scene::toString(d.format)) +
                            " is named twice (one depth per format)");
        out.push_back(found->format);
        start = comma + 1;
    }
    return out;
}

// ---- Per-frame state --------------------------------------------------------------------

namespace {

// What of scene::toJson does not reach a frame's pixels (frames.h, frameStateHash).
bool outsideFrameState(const std::string& key) {
    return key == "show.source_file" || key == "show.source_hash" || key == "show.frame_start" ||
           key == "show.frame_end" || key == "output.directory" ||
           // Derived from the metering window's states (hashed as camera.metering_window), and
           // not bit-identical across GPUs: a farm node's frame stays valid on another.
           key == "camera.metered_exposure";
}

void flatten(const nlohmann::json& j, const std::string& key, std::map<std::string, std::string>& out) {
    if (j.is_object()) {
        for (auto it = j.begin(); it != j.end(); ++it)
            flatten(it.value(), key.empty() ? it.key() : key + "." + it.key(), out);
    } else if (j.is_array() && !j.empty() && (j.front().is_object() || j.front().is_array())) {
        for (std::size_t i = 0; i < j.size(); ++i) flatten(j[i], key + "[" + std::to_string(i) + "]", out);
    } else if (!outsideFrameState(key)) {
        out[key] = j.dump();
    }
}

// The state's leaves by key; a text that is not JSON (a damaged stamp) has none.
std::map<std::string, std::string> stateLeaves(std::string_view json) {
    std::map<std::string, std::string> out;
    const nlohmann::json j = nlohmann::json::parse(json, nullptr, false);
    if (!j.is_discarded()) flatten(j, "", out);
    return out;
}

}  // namespace

std::string stampsAsText(const std::map<std::string, std::string>& stamps) {
    return nlohmann::json(stamps).dump();
}

std::map<std::string, std::string> stampsFromText(std::string_view text) {
    std::map<std::string, std::string> out;
    const nlohmann::json j = nlohmann::json::parse(text, nullptr, false);
    if (j.is_discarded() || !j.is_object()) return out;
    for (auto it = j.begin(); it != j.end(); ++it)
        if (it.value().is_string()) out[it.key()] = it.value().get<std::string>();
    return out;
}

std::string stampedParameters(scene::SceneState state, int domeSize, scene::QualityPreset quality) {
    state.dome.size = domeSize;
    state.quality = quality;
    return scene::toJson(state);
}

std::uint64_t frameStateHash(std::string_view parametersJson) {
    StableHash h;
    h.add(versionString());
    for (const auto& [key, value] : stateLeaves(parametersJson)) h.add(key).add(value);
    return h.value();
}

std::vector<std::string> changedStateKeys(std::string_view before, std::string_view now,
                                          std::size_t limit) {
    const auto a = stateLeaves(before), b = stateLeaves(now);
    std::vector<std::string> keys;
    auto note = [&](const std::string& k) {
        if (keys.size() < limit) keys.push_back(k);
        else if (keys.size() == limit) keys.push_back("...");
    };
    auto ia = a.begin();
    auto ib = b.begin();
    while (ia != a.end() || ib != b.end()) {
        if (ib == b.end() || (ia != a.end() && ia->first < ib->first)) {
            note(ia++->first);
        } else if (ia == a.end() || ib->first < ia->first) {
            note(ib++->first);
        } else {
            if (ia->second != ib->second) note(ia->first);
            ++ia;
            ++ib;
        }
    }
    return keys;
}

ExpectedFrame expectedFrame(const timeline::Show& show, const OutputSettings& settings,
                            std::int64_t frame) {
    scene::SceneState state = show.evaluateFrame(frame);
    // A metered frame is valid while the frames its meter reads are (exposure.h): the metered
    // value itself is left out of the hash.
    if (state.camera.metering == scene::Metering::Auto)
        state.camera.meteringWindow = meteringWindow(show, frame);
    ExpectedFrame e;
    e.size = settings.size.value_or(state.dome.size);
    e.quality = settings.quality.value_or(state.quality);
    e.parameters = stampedParameters(state, e.size, e.quality);
    e.frame = frame;
    const SequenceLayout layout = sequenceLayout(show, settings);
    e.exrPixelType = layout.output.exrPixelType;
    e.pngBits = layout.output.pngBits;
    e.tiffBits = layout.output.tiffBits;
    e.guides = settings.guides;
    return e;
}

namespace {

template <typename Get>
std::string checkStamps(const ExpectedFrame& e, Get get) {
    const std::optional<std::string> hash = get(k_stampStateHash);
    if (!hash) return std::string("no ") + k_stampStateHash + " stamp (rendered by an older dustdome)";
    if (*hash != hex16(frameStateHash(e.parameters))) {
        const std::optional<std::string> version = get(k_stampVersion);
        if (version && *version != versionString())
            return "was rendered by dustdome " + *version + ", this is " + std::string(versionString());
        const std::optional<std::string> before = get(k_stampParameters);
        const std::vector<std::string> keys =
            before ? changedStateKeys(*before, e.parameters) : std::vector<std::string>{};
        if (keys.empty()) return "was rendered from another scene state (hash " + *hash + ")";
        std::string what;
        for (const std::string& k : keys) what += (what.empty() ? "" : ", ") + k;
        return "was rendered before " + what + " changed";
    }
    const std::optional<std::string> quality = get(k_stampQuality);
    if (!quality) return std::string("no ") + k_stampQuality + " stamp";
    if (*quality != scene::toString(e.quality))
        return "rendered at quality " + *quality + ", not " + std::string(scene::toString(e.quality));
    const std::optional<std::string> frame = get(k_stampFrame);
    if (!frame || *frame != std::to_string(e.frame))
        return "stamped as frame " + frame.value_or("(none)") + ", not " + std::to_string(e.frame);
    return {};
}

FrameInspection inspectExr(const fs::path& path, const ExpectedFrame& e) {
    try {
        Imf::InputFile in(path.c_str(), Imf::globalThreadCount());
        const Imf::Header& h = in.header();
        const Imath::Box2i dw = h.dataWindow();
        const int w = dw.max.x - dw.min.x + 1, ht = dw.max.y - dw.min.y + 1;
        if (w != e.size || ht != e.size)
            return {FrameState::Invalid, "is " + std::to_string(w) + "x" + std::to_string(ht) +
                                             ", not " + std::to_string(e.size) + "x" +
                                             std::to_string(e.size)};
        const Imf::PixelType want =
            e.exrPixelType == scene::ExrPixelType::Float ? Imf::FLOAT : Imf::HALF;
        for (const char* c : {"R", "G", "B", "A"}) {
            const Imf::Channel* ch = h.channels().findChannel(c);
            if (!ch) return {FrameState::Invalid, std::string("has no channel ") + c};
            if (ch->type != want)
                return {FrameState::Invalid, std::string("channel ") + c + " is not " +
                                                 (want == Imf::FLOAT ? "float" : "half")};
        }
        const std::string why = checkStamps(e, [&](const char* key) -> std::optional<std::string> {
            if (const auto* s = h.findTypedAttribute<Imf::StringAttribute>(key)) return s->value();
            if (const auto* i = h.findTypedAttribute<Imf::IntAttribute>(key))
                return std::to_string(i->value());
            return std::nullopt;
        });
        if (!why.empty()) return {FrameState::Invalid, why};
        if (!in.isComplete()) return {FrameState::Invalid, "is truncated (not every scanline is there)"};
        // The offset table can be complete while the data is cut short: decode every scanline
        // (of one channel; EXR decompresses whole chunks anyway) so that a truncated or corrupt
        // frame is caught here rather than in the edit suite.
        std::vector<float> alpha(std::size_t(w) * std::size_t(ht));
        Imf::FrameBuffer fb;
        char* base = reinterpret_cast<char*>(alpha.data()) -
                     (std::ptrdiff_t(dw.min.x) + std::ptrdiff_t(dw.min.y) * w) * std::ptrdiff_t(sizeof(float));
        fb.insert("A", Imf::Slice(Imf::FLOAT, base, sizeof(float), sizeof(float) * std::size_t(w)));
        in.setFrameBuffer(fb);
        in.readPixels(dw.min.y, dw.max.y);
        return {FrameState::Complete, {}};
    } catch (const std::exception& ex) {
        return {FrameState::Invalid, std::string("cannot be read as EXR: ") + ex.what()};
    }
}

// A display-referred frame (PNG, TIFF, JPEG) read whole, with its depth (0: not checked) and
// stamps.
// A review file (an 8-bit PNG, a JPEG) has the dome guides iff they were asked for (--guides);
// a delivery file never has them.
FrameInspection inspectPreview(const image::Image& img, int bits, int wantBits,
                               const std::map<std::string, std::string>& stamps,
                               const ExpectedFrame& e, bool review) {
    const bool hasGuides = stamps.count(k_stampGuides) > 0;
    if (hasGuides && !(review && e.guides))
        return {FrameState::Invalid, "has the dome guides drawn on it (rendered with --guides)"};
    if (img.width != e.size || img.height != e.size)
        return {FrameState::Invalid, "is " + std::to_string(img.width) + "x" +
                                         std::to_string(img.height) + ", not " +
                                         std::to_string(e.size) + "x" + std::to_string(e.size)};
    if (wantBits != 0 && bits != wantBits)
        return {FrameState::Invalid, "has " + std::to_string(bits) + "-bit samples, not " +
                                         std::to_string(wantBits) + "-bit"};
    const std::string why = checkStamps(e, [&](const char* key) -> std::optional<std::string> {
        const auto it = stamps.find(key);
        if (it == stamps.end()) return std::nullopt;
        return it->second;
    });
    if (!why.empty()) return {FrameState::Invalid, why};
    if (review && e.guides && !hasGuides)
        return {FrameState::Invalid, "has no dome guides (rendered without --guides)"};
    return {FrameState::Complete, {}};
}

FrameInspection inspectPng(const fs::path& path, const ExpectedFrame& e) {
    try {
        image::PngInfo info;
        const image::Image img = image::readPng(path, &info);
        return inspectPreview(img, info.bitDepth, e.pngBits, info.text, e, info.bitDepth == 8);
    } catch (const std::exception& ex) {
        return {FrameState::Invalid, std::string("cannot be read as PNG: ") + ex.what()};
    }
}

FrameInspection inspectTiff(const fs::path& path, const ExpectedFrame& e) {
    try {
        image::TiffInfo info;
        const image::Image img = image::readTiff(path, &info);
        return inspectPreview(img, info.bitDepth, e.tiffBits, stampsFromText(info.description), e, false);
    } catch (const std::exception& ex) {
        return {FrameState::Invalid, std::string("cannot be read as TIFF: ") + ex.what()};
    }
}

FrameInspection inspectJpeg(const fs::path& path, const ExpectedFrame& e) {
    try {
        image::JpegInfo info;
        const image::Image img = image::readJpeg(path, &info);
        return inspectPreview(img, 8, 8, stampsFromText(info.comment), e, true);
    } catch (const std::exception& ex) {
        return {FrameState::Invalid, std::string("cannot be read as JPEG: ") + ex.what()};
    }
}

}  // namespace

FrameInspection inspectFrame(const fs::path& path, const ExpectedFrame& expected) {
    std::error_code ec;
    if (!fs::exists(path, ec)) return {FrameState::Missing, "no file " + path.string()};
    const fs::path ext = path.extension();
    FrameInspection r = ext == ".png"   ? inspectPng(path, expected)
                        : ext == ".tif" ? inspectTiff(path, expected)
                        : ext == ".jpg" ? inspectJpeg(path, expected)
                                        : inspectExr(path, expected);
    if (r.state == FrameState::Invalid) r.reason = path.string() + " " + r.reason;
    return r;
}

FrameInspection inspectFrameFiles(const SequenceLayout& layout, const ExpectedFrame& expected) {
    std::optional<FrameInspection> invalid;
    for (const fs::path& p : layout.frameFiles(expected.frame)) {
        FrameInspection r = inspectFrame(p, expected);
        if (r.state == FrameState::Missing) return r;
        if (r.state == FrameState::Invalid && !invalid) invalid = std::move(r);
    }
    return invalid.value_or(FrameInspection{FrameState::Complete, {}});
}

std::string_view toString(FrameState s) {
    switch (s) {
        case FrameState::Complete: return "complete";
        case FrameState::Missing: return "missing";
        case FrameState::Invalid: return "invalid";
    }
    return "?";
}

// ---- Claims ----------------------------------------------------------------------------

namespace {

constexpr const char* k_claimFolder = ".dustdome";
constexpr const char* k_claimPrefix = "claim-";

std::string hostName() {
    char buf[256] = {0};
    if (::gethostname(buf, sizeof buf - 1) != 0 || buf[0] == 0) return "unknown-host";
    for (char* c = buf; *c; ++c)
        if (*c == '/' || *c == ' ') *c = '_';
    return buf;
}

std::string utcNow() {
    const std::time_t t = std::time(nullptr);
    std::tm tm{};
    gmtime_r(&t, &tm);
    char buf[32];
    std::strftime(buf, sizeof buf, "%Y-%m-%dT%H:%M:%SZ", &tm);
    return buf;
}

// What a claim file says. Format, one item per line: "dustdome render claim", "pid N",
// "host H", "started T", "contact-sheet yes|no", "frames A-B,C,...".
struct ClaimText {
    std::string pid, host, started;
    bool contactSheet = false;
    std::vector<FrameRange> frames;
};

ClaimText parseClaim(const std::string& text) {
    ClaimText c;
    std::size_t start = 0;
    while (start < text.size()) {
        std::size_t end = text.find('\n', start);
        if (end == std::string::npos) end = text.size();
        const std::string_view line(text.data() + start, end - start);
        const std::size_t space = line.find(' ');
        const std::string_view key = line.substr(0, space);
        const std::string_view value =
            space == std::string_view::npos ? std::string_view{} : line.substr(space + 1);
        if (key == "pid") c.pid = value;
        if (key == "host") c.host = value;
        if (key == "started") c.started = value;
        if (key == "contact-sheet") c.contactSheet = value == "yes";
        if (key == "frames" && !value.empty()) {
            try {
                c.frames = parseFrameRanges(value);
            } catch (const Error&) {
                c.frames = {{std::numeric_limits<std::int64_t>::min(),
                             std::numeric_limits<std::int64_t>::max()}};  // unreadable: all
            }
        }
        start = end + 1;
    }
    return c;
}

// The first frame in both sorted, disjoint range lists, if any.
std::optional<std::int64_t> firstShared(const std::vector<FrameRange>& a,
                                        const std::vector<FrameRange>& b) {
    std::size_t i = 0, j = 0;
    while (i < a.size() && j < b.size()) {
        const std::int64_t lo = std::max(a[i].first, b[j].first);
        const std::int64_t hi = std::min(a[i].last, b[j].last);
        if (lo <= hi) return lo;
        if (a[i].last < b[j].last)
            ++i;
        else
            ++j;
    }
    return std::nullopt;
}

std::vector<FrameRange> sortedDisjoint(std::vector<FrameRange> r) {
    std::sort(r.begin(), r.end(),
              [](const FrameRange& a, const FrameRange& b) { return a.first < b.first; });
    std::vector<FrameRange> out;
    for (const FrameRange& x : r) {
        if (!out.empty() && x.first <= out.back().last)
            out.back().last = std::max(out.back().last, x.last);
        else
            out.push_back(x);
    }
    return out;
}

bool inRanges(const std::vector<FrameRange>& sorted, std::int64_t f) {
    const auto it =
        std::upper_bound(sorted.begin(), sorted.end(), f,
                         [](std::int64_t v, const FrameRange& r) { return v < r.first; });
    return it != sorted.begin() && f <= std::prev(it)->last;
}

}  // namespace

std::optional<std::int64_t> frameOfFile(const SequenceLayout& layout,
                                        const std::string& relativePath) {
    // Every run of digits, and every part of one, is a candidate frame number (a digit in the
    // pattern's text may adjoin {frame}); the candidate is the frame if that frame's file name is
    // exactly this one.
    const std::string& p = relativePath;
    for (std::size_t a = 0; a < p.size();) {
        if (p[a] < '0' || p[a] > '9') {
            ++a;
            continue;
        }
        std::size_t b = a;
        while (b < p.size() && p[b] >= '0' && p[b] <= '9') ++b;
        for (std::size_t i = a; i < b; ++i)
            for (std::size_t j = i + 1; j <= b && j - i <= 18; ++j) {
                std::int64_t f = 0;
                std::from_chars(p.data() + i, p.data() + j, f);
                for (const std::int64_t candidate : {f, -f}) {
                    if (candidate < 0 && (i == 0 || p[i - 1] != '-')) continue;
                    for (const scene::ImageFormat fmt : scene::k_imageFormats)
                        if ((layout.frameFile(candidate, fmt).lexically_relative(layout.directory))
                                .generic_string() == p)
                            return candidate;
                }
            }
        a = b;
    }
    return std::nullopt;
}

OutputClaim::OutputClaim(const SequenceLayout& layout, const std::vector<std::int64_t>& frames,
                         bool contactSheet) {
    const fs::path folder = layout.directory / k_claimFolder;
    std::error_code ec;
    fs::create_directories(folder, ec);
    if (ec) throw Error("cannot create '" + folder.string() + "': " + ec.message());
    const std::vector<FrameRange> mine = rangesOf(frames);
    {
        // Taking a claim is quick; a render that waits longer than this for another to take
        // its claim has found a lock that is not being released (a hung file system).
        const FileLock registry(folder / "claims.lock", std::chrono::seconds(30));
        if (registry.unsupported()) {
            std::fprintf(stderr,
                         "dustdome: %s has no file locks: two renders into it are not kept "
                         "apart\n",
                         layout.directory.string().c_str());
        } else if (!registry.held()) {
            throw Error("cannot lock " + (folder / "claims.lock").string() +
                        " (another dustdome has held it for 30 s)");
        }
        for (const auto& entry : fs::directory_iterator(folder, ec)) {
            const std::string name = entry.path().filename().string();
            if (name.rfind(k_claimPrefix, 0) != 0) continue;
            const int fd = ::open(entry.path().c_str(), O_RDONLY | O_NONBLOCK | O_CLOEXEC);
            if (fd < 0) continue;
            if (::flock(fd, LOCK_EX | LOCK_NB) == 0) {
                // Nobody holds it: its render is gone. Removed under its own lock and the
                // registry's, so no render can be taking it at the same time.
                fs::remove(entry.path(), ec);
                ::close(fd);
                continue;
            }
            ::close(fd);
            ClaimText other;
            try {
                other = parseClaim(readFile(entry.path(), std::uint64_t{64} << 20));
            } catch (const Error&) {
                continue;  // removed between the listing and the read: its render ended
            }
            const std::string who = "another dustdome (pid " + other.pid + " on " + other.host +
                                    ", started " + other.started + "; " + entry.path().string() +
                                    ")";
            if (const auto f = firstShared(mine, sortedDisjoint(other.frames)))
                throw Error("frame " + std::to_string(*f) + " in " + layout.directory.string() +
                            " is being rendered by " + who +
                            "; wait for it to finish, or render other --frames");
            if (contactSheet && other.contactSheet)
                throw Error(layout.contactSheetFile().string() + " is being written by " + who +
                            "; render without --contact-sheet, or wait for it to finish");
        }
        if (!registry.held()) return;
        static std::atomic<unsigned> counter{0};
        m_file = folder / (std::string(k_claimPrefix) + hostName() + "-" +
                           std::to_string(::getpid()) + "-" + std::to_string(counter++));
        m_fd = ::open(m_file.c_str(), O_RDWR | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
        if (m_fd < 0 || ::flock(m_fd, LOCK_EX | LOCK_NB) != 0)
            throw Error("cannot claim frames in " + layout.directory.string() + ": " +
                        m_file.string() + ": " + std::strerror(errno));
        const std::string text = "dustdome render claim\npid " + std::to_string(::getpid()) +
                                 "\nhost " + hostName() + "\nstarted " + utcNow() +
                                 "\ncontact-sheet " + (contactSheet ? "yes" : "no") + "\nframes " +
                                 toString(mine) + "\n";
        if (!writeAll(m_fd, text.data(), text.size()))
            throw Error("cannot write " + m_file.string() + ": " + std::strerror(errno));
    }

    // What killed renders left of these frames: their files' temporaries.
    std::set<fs::path> folders{layout.directory};
    if (layout.pattern.find('/') != std::string::npos)
        for (const std::int64_t f : frames)
            for (const fs::path& file : layout.frameFiles(f)) folders.insert(file.parent_path());
    const std::string sheet = layout.contactSheetFile().filename().string();
    for (const fs::path& dir : folders) {
        for (const auto& entry : fs::directory_iterator(dir, ec)) {
            const std::optional<std::string> target =
                atomicTemporaryTarget(entry.path().filename().string());
            if (!target) continue;
            const std::string relative = (entry.path().parent_path() / *target)
                                             .lexically_relative(layout.directory)
                                             .generic_string();
            const std::optional<std::int64_t> f = frameOfFile(layout, relative);
            const bool ours = (f && inRanges(mine, *f)) ||
                              (contactSheet && dir == layout.directory && *target == sheet);
            if (ours && fs::remove(entry.path(), ec)) ++m_removed;
        }
    }
}

OutputClaim::~OutputClaim() {
    if (m_fd < 0) return;
    std::error_code ec;
    fs::remove(m_file, ec);  // before the lock is released: no one can take a removed claim
    ::close(m_fd);
}

int contactThumbnailSize(std::size_t frames, int domeSize) {
    const int cols = std::max(1, int(std::ceil(std::sqrt(double(frames)))));
    return std::min(std::clamp(4096 / cols, 32, 256), domeSize);
}

// ---- Memory ----------------------------------------------------------------------------

namespace {

// What FrameRenderer builds (frame_renderer.cpp, render/scene_preparer.h): a pyramid of 4 levels
// (level 0 included, fewer for small grids), stars in passes of 8 on the GPU
// (gpu_renderer.cpp: a pass packs the dust and 3 stars' depths into one RGBA texture, 4 more
// into a second, the 8th into a third, all float32).
constexpr int k_pyramidLevels = 4;
constexpr std::size_t k_starsPerPass = 8;
// The process itself: libraries, Mesa, OCIO, the scattering tables (`dustdome info` peaks at
// 96 MiB; docs/farm.md).
constexpr std::uint64_t k_processBytes = std::uint64_t{256} << 20;

std::uint64_t add(std::uint64_t a, std::uint64_t b) {
    return a > UINT64_MAX - b ? UINT64_MAX : a + b;
}
std::uint64_t mul(std::uint64_t a, std::uint64_t b) {
    std::uint64_t r = 0;
    return __builtin_mul_overflow(a, b, &r) ? UINT64_MAX : r;
}

}  // namespace

std::uint64_t RenderMemory::total() const {
    std::uint64_t t = 0;
    for (const std::uint64_t b :
         {dust, starDepths, emission, gpuCopies, litVolume, multipleScattering, cubeFaces, domemaster, contactSheet,
          process})
        t = add(t, b);
    return t;
}

std::string RenderMemory::describe() const {
    std::string s;
    auto item = [&](const char* what, std::uint64_t b) {
        if (b == 0) return;
        if (!s.empty()) s += ", ";
        s += std::string(what) + " " + volumes::formatBytes(b);
    };
    item("dust and its pyramid", dust);
    if (!dustSizeKnown)
        s += (s.empty() ? "" : ", ") + std::string("dust (size unknown until read)");
    item("star depths", starDepths);
    item("emission", emission);
    item("GL textures", gpuCopies);
    item("lit volume", litVolume);
    item("multiple scattering", multipleScattering);
    item("cube faces", cubeFaces);
    item("domemaster", domemaster);
    item("contact sheet", contactSheet);
    item("process", process);
    return s;
}

RenderMemory estimateRenderMemory(const timeline::Show& show, const RenderMemoryInputs& in) {
    const scene::SceneState state = show.evaluateFrame(show.firstFrame());
    RenderMemory m;
    m.process = k_processBytes;

    // Volumes (DESIGN.md "Illumination", "Multiple scattering"): float32 dust per level, one
    // float32 depth grid per star per level; level i+1 has ceil(n/2) voxels per axis.
    const scene::DustSource& dust = state.nebula.dust;
    std::optional<volumes::GridDims> dims;
    if (dust.kind == scene::VolumeSourceKind::Generator) {
        dims = volumes::generatorDims(dust.generator, volumes::Box{dust.box.origin, dust.box.size});
    } else if (dust.kind == scene::VolumeSourceKind::File) {
        if (const auto shape = volumes::probeVolume(dust.file)) dims = shape->dims;
    }
    m.dustSizeKnown = dims.has_value();
    std::uint64_t levelVoxels = 0, level0Voxels = 0;
    if (dims) {
        const int levels = std::min(k_pyramidLevels, volumes::maxPyramidLevels(*dims));
        volumes::GridDims d = *dims;
        level0Voxels = d.voxelCount();
        for (int i = 0; i < levels; ++i) {
            levelVoxels = add(levelVoxels, d.voxelCount());
            d = {(d.nx + 1) / 2, (d.ny + 1) / 2, (d.nz + 1) / 2};
        }
    }
    const std::uint64_t stars = state.stars.size();
    m.dust = mul(levelVoxels, 4);
    m.starDepths = mul(mul(levelVoxels, 4), stars);
    if (state.nebula.emission.kind == scene::VolumeSourceKind::File)
        if (const auto shape = volumes::probeVolume(state.nebula.emission.file))
            m.emission = shape->dims.bytes(12);
    if (in.gpu) {
        // Per level and pass: 4 channels (dust + 3 stars), 4 more past 3 stars, 1 past 7; the
        // packing buffer of the largest texture; the emission as RGB float32.
        const std::uint64_t passes =
            std::max<std::uint64_t>(1, (stars + k_starsPerPass - 1) / k_starsPerPass);
        std::uint64_t channels = 0;
        for (std::uint64_t p = 0; p < passes; ++p) {
            const std::uint64_t count = std::min<std::uint64_t>(
                k_starsPerPass, stars - std::min(stars, p * k_starsPerPass));
            channels += 4 + (count > 3 ? 4 : 0) + (count > 7 ? 1 : 0);
        }
        m.gpuCopies =
            add(add(mul(mul(levelVoxels, 4), channels), mul(level0Voxels, 16)), m.emission);
        // The lit volume (gpu_renderer.cpp, bake.comp): RGBA32F at level 0, kept per pass.
        m.litVolume = mul(mul(level0Voxels, 16), passes);
    } else {
        // The CPU's lit volume (cpu_renderer.cpp's LitGrid): RGBA float32 at level 0, one pass
        // at a time.
        m.litVolume = mul(level0Voxels, 16);
    }
    // With the object-space multiple scattering the lit volume holds it in the same texels
    // (bake.comp); the exact zones compute theirs from the moments (below), so it adds nothing.
    // The object-space multiple scattering itself (render/multiple_scattering.h): ScenePreparer
    // keeps each star's solution for unit light and their sum, and the GPU a copy of the sum, each
    // three RGBA float32 grids (a channel each) on the tally grid that computeMultipleScattering
    // uses (render::multipleScatteringTallyDims).
    if (state.multipleScattering == scene::MultipleScattering::Object && dims && stars > 0) {
        const int edge = render::multipleScatteringParams(in.output.quality.value_or(state.quality)).maxGridEdge;
        const volumes::GridDims d = render::multipleScatteringTallyDims(*dims, edge);
        m.multipleScattering = mul(mul(d.voxelCount(), 3 * 16), stars + 1 + (in.gpu ? 1 : 0));
    }

    // Images: RGBA float32 (16 B per pixel). The dome: resampled, colour-converted, the preview,
    // its readback and the encoded file. The faces: 6 of W x W, W = --face-size or the full
    // resolution 2N/pi (DESIGN.md "Conventions"). On the CPU, the six faces with their multires
    // levels (4/3: the sum of 1/4 per level). On the GPU (frame_renderer.cpp, issue 19 item 5)
    // the faces are the cube texture the resampler reads (6); the ray-caster keeps, for one
    // face, the march's radiance and transmittance targets and the star passes' sums with their
    // levels (3 x 4/3), and where it combines multires levels or a background on the CPU, that
    // face's levels, its combined image and its transmittance (4/3 + 2).
    const int n = in.output.size.value_or(state.dome.size);
    const fisheye::DomemasterSpec spec{n, state.dome.fovDeg, state.dome.tiltDeg};
    const std::uint64_t w = in.faceSize > 0 ? std::uint64_t(in.faceSize)
                                            : std::uint64_t(fisheye::fullResolutionFaceSize(spec));
    const std::uint64_t face = mul(mul(w, w), 16);
    m.cubeFaces = in.gpu ? add(mul(face, 6), add(mul(face, 4), mul(face, 10) / 3))
                         : mul(face, 8);  // 6 faces x 4/3
    m.domemaster = mul(mul(std::uint64_t(n) * std::uint64_t(n), 16), 5);
    if (in.contactSheet) {
        // One RGB float32 thumbnail per frame, and the sheet they make.
        const std::uint64_t t = std::uint64_t(contactThumbnailSize(in.frames, n));
        m.contactSheet = mul(mul(mul(t, t), 12), mul(std::uint64_t(in.frames), 2));
    }
    return m;
}

void checkRenderMemory(const RenderMemory& need, std::uint64_t budgetBytes) {
    if (need.total() <= budgetBytes) return;
    throw Error("this render needs about " + volumes::formatBytes(need.total()) + " (" +
                need.describe() + "), more than the memory budget of " +
                volumes::formatBytes(budgetBytes) +
                "; use fewer stars, a coarser grid, a smaller --size or --face-size, or raise "
                "the budget (--memory-budget GiB)");
}

}  // namespace dustdome::sequence
