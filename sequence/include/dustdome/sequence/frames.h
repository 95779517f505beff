#pragma once
// The files of a show's domemaster sequence: which frames to render (`--frames`), where each frame
// goes (the show's output.pattern, or `--pattern`), what every frame is stamped with, and the
// check that `dustdome render --resume` and `dustdome farm` use to tell a finished frame from a
// missing or broken one. Stable interface: `dustdome farm` builds on it.
//
// The command (docs/rendering-shows.md):
//   dustdome render SHOW.yaml [--frames A-B[,C-D]...] [--quality draft|preview|final]
//                   [--out DIR] [--pattern P] [--size N] [--resume] [--float] [--png]
//                   [--contact-sheet] [--ocio FILE] [--cpu] [--quiet]
// Exit status: 0 when every selected frame is done, 1 on an error (message on stderr),
// k_exitInterrupted (130) when SIGINT/SIGTERM stopped it after the last complete frame.
#include "dustdome/scene/scene.h"

#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace dustdome::timeline {
class Show;
}

namespace dustdome::sequence {

inline constexpr int k_exitInterrupted = 130;  // 128 + SIGINT, as shells report it

// EXR header attributes / PNG tEXt keys stamped into every frame.
inline constexpr const char* k_stampShow = "dustdome:show";              // string: show name
inline constexpr const char* k_stampFrame = "dustdome:frame";            // int
inline constexpr const char* k_stampTime = "dustdome:time";              // float, seconds
inline constexpr const char* k_stampParameters = "dustdome:parameters";  // string: scene JSON
inline constexpr const char* k_stampVersion = "dustdome:version";        // string
inline constexpr const char* k_stampShowHash = "dustdome:showHash";      // string: 16 hex digits
inline constexpr const char* k_stampQuality = "dustdome:quality";        // draft|preview|final
inline constexpr const char* k_stampColorspace = "dustdome:colorspace";  // EXR only
// What ray-cast the frame: the GL vendor and renderer, or "cpu" (issue 17 item 4).
inline constexpr const char* k_stampRenderer = "dustdome:renderer";
inline constexpr const char* k_stampView = "dustdome:view";  // dome|perspective|cube

// One inclusive range of frames.
struct FrameRange {
    std::int64_t first = 0;
    std::int64_t last = 0;
    bool operator==(const FrameRange&) const = default;
};

// Parses `--frames`: comma-separated items, each "N" or "A-B" with A <= B (negative frames are
// written "-5--1" or "-5"). Throws dustdome::Error quoting the bad item for anything else
// (empty, "5-3", "a-b", "1-2-3").
std::vector<FrameRange> parseFrameRanges(std::string_view spec);

// The frames of `ranges` in ascending order, each once; no ranges: the show's whole range.
// Throws dustdome::Error when a range reaches outside [showFirst, showLast].
std::vector<std::int64_t> selectFrames(const std::vector<FrameRange>& ranges,
                                       std::int64_t showFirst, std::int64_t showLast);

// The options of `dustdome render` that decide what files a frame produces.
struct OutputSettings {
    std::filesystem::path directory;  // --out; empty: the show's output.directory
    std::string pattern;              // --pattern; empty: the show's output.pattern
    std::optional<scene::QualityPreset> quality;  // --quality; empty: the show's
    std::optional<int> size;          // --size: domemaster edge in pixels; empty: the show's
    bool floatExr = false;            // --float: 32-bit EXR (else the show's exr_pixel_type)
    bool png = false;                 // --png: PNG previews too (also when the show asks)
};

// Where a show's frames go, resolved from the show and the options.
struct SequenceLayout {
    std::string showName;
    std::filesystem::path directory;
    std::string pattern;                     // checked by scene::checkFramePattern
    std::vector<scene::ImageFormat> formats; // Exr first; Png when previews are asked for
    scene::Output output;                    // the show's output section (for framePath)

    // directory / pattern with {show}, {frame}, {ext} filled in.
    std::filesystem::path frameFile(std::int64_t frame, scene::ImageFormat format) const;
    // Every file of one frame, in `formats` order.
    std::vector<std::filesystem::path> frameFiles(std::int64_t frame) const;
    // directory / "{show}.contact.png" (`--contact-sheet`).
    std::filesystem::path contactSheetFile() const;
};

// Throws dustdome::Error for a bad --pattern (naming it and what is wrong).
SequenceLayout sequenceLayout(const timeline::Show& show, const OutputSettings& settings);

// What a finished frame file must be.
struct ExpectedFrame {
    int size = 0;                  // width = height
    std::uint64_t showHash = 0;    // scene::ShowInfo::sourceHash
    scene::QualityPreset quality = scene::QualityPreset::Preview;
    std::int64_t frame = 0;
    // Only for EXR files: 32-bit float channels (else half).
    scene::ExrPixelType exrPixelType = scene::ExrPixelType::Half;
};

// The expectation for `frame` of `show` rendered with `settings`.
ExpectedFrame expectedFrame(const timeline::Show& show, const OutputSettings& settings,
                            std::int64_t frame);

enum class FrameState { Complete = 0, Missing = 1, Invalid = 2 };

struct FrameInspection {
    FrameState state = FrameState::Missing;
    std::string reason;  // empty when Complete; says what is wrong otherwise
};

// Checks one frame file (EXR or PNG, by extension) without trusting its name: Missing when there
// is no file; Invalid (with the reason) when its header cannot be read, it is truncated, its
// size, channels (R, G, B, A) or pixel type differ, or its stamps name another frame, show hash
// or quality; otherwise Complete. Never throws for a bad file.
FrameInspection inspectFrame(const std::filesystem::path& path, const ExpectedFrame& expected);

// The first file of the frame that is not Complete (Missing before Invalid in file order), or
// Complete when every file of the frame is.
FrameInspection inspectFrameFiles(const SequenceLayout& layout, const ExpectedFrame& expected);

std::string_view toString(FrameState s);

}  // namespace dustdome::sequence
