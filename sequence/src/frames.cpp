#include "dustdome/sequence/frames.h"

#include "dustdome/base/error.h"
#include "dustdome/base/hash.h"
#include "dustdome/image/png.h"
#include "dustdome/timeline/show.h"

#include <ImfChannelList.h>
#include <ImfFrameBuffer.h>
#include <ImfHeader.h>
#include <ImfInputFile.h>
#include <ImfIntAttribute.h>
#include <ImfStringAttribute.h>
#include <ImfThreading.h>

#include <algorithm>
#include <charconv>
#include <cinttypes>
#include <cstdio>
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
        " (expected frames like '12', '0-99' or '0-9,20-29': integers, ranges A-B with A <= B)";
    std::vector<FrameRange> out;
    if (trim(spec).empty()) throw Error("--frames is empty" + usage);
    std::size_t start = 0;
    while (start <= spec.size()) {
        std::size_t comma = spec.find(',', start);
        if (comma == std::string_view::npos) comma = spec.size();
        const std::string item = trim(spec.substr(start, comma - start));
        const std::string bad = "--frames '" + std::string(spec) + "': bad item '" + item + "'";
        if (item.empty()) throw Error(bad + usage);
        // The separating '-' is the first one after the first character (a leading '-' is a sign).
        const std::size_t dash = item.find('-', 1);
        FrameRange r;
        if (dash == std::string::npos) {
            if (!parseInt(item, r.first)) throw Error(bad + usage);
            r.last = r.first;
        } else {
            if (!parseInt(trim(std::string_view(item).substr(0, dash)), r.first) ||
                !parseInt(trim(std::string_view(item).substr(dash + 1)), r.last))
                throw Error(bad + usage);
            if (r.last < r.first)
                throw Error(bad + ": the range ends before it starts" + usage);
        }
        out.push_back(r);
        start = comma + 1;
    }
    return out;
}

std::vector<std::int64_t> selectFrames(const std::vector<FrameRange>& ranges, std::int64_t showFirst,
                                       std::int64_t showLast) {
    if (ranges.empty()) {
        std::vector<std::int64_t> all;
        for (std::int64_t f = showFirst; f <= showLast; ++f) all.push_back(f);
        return all;
    }
    std::set<std::int64_t> frames;
    for (const FrameRange& r : ranges) {
        if (r.first < showFirst || r.last > showLast)
            throw Error("--frames " + std::to_string(r.first) + "-" + std::to_string(r.last) +
                        " reaches outside the show's frames " + std::to_string(showFirst) + "-" +
                        std::to_string(showLast));
        for (std::int64_t f = r.first; f <= r.last; ++f) frames.insert(f);
    }
    return {frames.begin(), frames.end()};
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
    if (const std::string err = scene::checkFramePattern(l.pattern); !err.empty())
        throw Error("--pattern '" + l.pattern + "' " + err);
    l.formats = {scene::ImageFormat::Exr};
    const bool showPng = std::find(state.output.formats.begin(), state.output.formats.end(),
                                   scene::ImageFormat::Png) != state.output.formats.end();
    if (settings.png || showPng) l.formats.push_back(scene::ImageFormat::Png);
    return l;
}

ExpectedFrame expectedFrame(const timeline::Show& show, const OutputSettings& settings,
                            std::int64_t frame) {
    const scene::SceneState state = show.evaluateFrame(frame);
    ExpectedFrame e;
    e.size = settings.size.value_or(state.dome.size);
    e.showHash = state.show.sourceHash;
    e.quality = settings.quality.value_or(state.quality);
    e.frame = frame;
    e.exrPixelType = settings.floatExr ? scene::ExrPixelType::Float : state.output.exrPixelType;
    return e;
}

namespace {

template <typename Get>
std::string checkStamps(const ExpectedFrame& e, Get get) {
    const std::optional<std::string> hash = get(k_stampShowHash);
    if (!hash) return std::string("no ") + k_stampShowHash + " stamp";
    if (*hash != hex16(e.showHash))
        return "rendered from another version of the show (hash " + *hash + ", now " +
               hex16(e.showHash) + ")";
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

FrameInspection inspectPng(const fs::path& path, const ExpectedFrame& e) {
    try {
        image::PngInfo info;
        const image::Image img = image::readPng(path, &info);
        if (img.width != e.size || img.height != e.size)
            return {FrameState::Invalid, "is " + std::to_string(img.width) + "x" +
                                             std::to_string(img.height) + ", not " +
                                             std::to_string(e.size) + "x" + std::to_string(e.size)};
        const std::string why = checkStamps(e, [&](const char* key) -> std::optional<std::string> {
            const auto it = info.text.find(key);
            if (it == info.text.end()) return std::nullopt;
            return it->second;
        });
        if (!why.empty()) return {FrameState::Invalid, why};
        return {FrameState::Complete, {}};
    } catch (const std::exception& ex) {
        return {FrameState::Invalid, std::string("cannot be read as PNG: ") + ex.what()};
    }
}

}  // namespace

FrameInspection inspectFrame(const fs::path& path, const ExpectedFrame& expected) {
    std::error_code ec;
    if (!fs::exists(path, ec)) return {FrameState::Missing, "no file " + path.string()};
    FrameInspection r = path.extension() == ".png" ? inspectPng(path, expected)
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

}  // namespace dustdome::sequence
