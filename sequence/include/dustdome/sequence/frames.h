#pragma once
// The files of a show's domemaster sequence: which frames to render (`--frames`), where each frame
// goes (the show's output.pattern, or `--pattern`), what every frame is stamped with, and the
// check that `dustdome render --resume` and `dustdome farm` use to tell a finished frame from a
// missing or broken one. Stable interface: `dustdome farm` builds on it.
//
// The command (docs/rendering-shows.md):
//   dustdome render SHOW.yaml [--frames A-B[,C-D]...] [--quality draft|preview|final]
//                   [--out DIR] [--pattern P | --naming imersa] [--size N] [--resume]
//                   [--format F,...] [--float] [--png] [--contact-sheet] [--movie F.mp4]
//                   [--ocio FILE] [--cpu] [--quiet]
// Exit status: 0 when every selected frame is done, 1 on an error (message on stderr),
// k_exitInterrupted (130) when SIGINT/SIGTERM stopped it after the last complete frame.
#include "dustdome/scene/scene.h"

#include <cstdint>
#include <filesystem>
#include <map>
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
// The hash of what the frame's pixels depend on (frameStateHash): 16 hex digits.
inline constexpr const char* k_stampStateHash = "dustdome:stateHash";
inline constexpr const char* k_stampQuality = "dustdome:quality";        // draft|preview|final
inline constexpr const char* k_stampColorspace = "dustdome:colorspace";  // EXR only
// What ray-cast the frame: the GL vendor and renderer, or "cpu" (issue 17 item 4).
inline constexpr const char* k_stampRenderer = "dustdome:renderer";
inline constexpr const char* k_stampView = "dustdome:view";  // dome|perspective|cube
// Only on review files with the dome guides drawn (--guides): what the guides are.
inline constexpr const char* k_stampGuides = "dustdome:guides";
// string: the stops the frame was exposed with (scene::appliedExposure: the metered value plus
// camera.exposure, or camera.exposure alone)
inline constexpr const char* k_stampExposure = "dustdome:exposure";
// Half EXRs: how many values were clamped to ±65504 (image::writeExr; docs/color.md).
inline constexpr const char* k_stampClampedToHalf = "dustdome:clampedToHalf";

// One inclusive range of frames.
struct FrameRange {
    std::int64_t first = 0;
    std::int64_t last = 0;
    std::int64_t step = 1;  // every step-th frame from first ("A-B:S")
    bool operator==(const FrameRange&) const = default;
};

// Parses `--frames`: comma-separated items, each "N", "A-B" with A <= B, or "A-B:S" for every
// S-th frame from A (S >= 1; negative frames are written "-5--1" or "-5"). Throws
// dustdome::Error quoting the bad item for anything else (empty, "5-3", "a-b", "1-2-3", "0-9:0").
std::vector<FrameRange> parseFrameRanges(std::string_view spec);

// The most frames one render takes: 4.6 hours at 60 fps, in 8 MB of frame numbers. A longer
// show is rendered in parts (--frames) or on a farm (issue 18: `--frames 0-100000000` took
// 2 GB to list its frames before rendering one, and a show ending at frame 10^15 more).
inline constexpr std::int64_t k_maxFramesPerRender = 1'000'000;

// The frames of `ranges` in ascending order, each once; no ranges: the show's whole range.
// Throws dustdome::Error when a range reaches outside [showFirst, showLast], or when the
// selection has more than k_maxFramesPerRender frames (counted before any is listed).
std::vector<std::int64_t> selectFrames(const std::vector<FrameRange>& ranges,
                                       std::int64_t showFirst, std::int64_t showLast);

// Sorted frames as the fewest ranges ("0-23,30-40").
std::vector<FrameRange> rangesOf(const std::vector<std::int64_t>& sortedFrames);
std::string toString(const std::vector<FrameRange>& ranges);

// One delivered file format and its depth, as `--format` names it: exr (half), exr-float,
// png (8 bits, dithered), png16, tiff (8 bits, dithered), tiff16, jpeg (8 bits, dithered).
struct DeliveryFormat {
    scene::ImageFormat format = scene::ImageFormat::Exr;
    int bits = 16;  // EXR: 16 (half) or 32 (float); PNG and TIFF: 8 or 16; JPEG: 8
    bool operator==(const DeliveryFormat&) const = default;
};

// Parses `--format`: comma-separated names, each format at most once. Throws dustdome::Error
// naming the bad item and the known names.
std::vector<DeliveryFormat> parseDeliveryFormats(std::string_view spec);

// The pattern of a named naming convention (`--naming`): "imersa" gives
// "{show}_{frame:05d}.{ext}", the Name_00001.png of issue 20 (IMERSA's fulldome practice: one
// folder per sequence, the name, a separator and a zero-padded frame number of at least 4
// digits). Throws dustdome::Error for any other name.
std::string namingPattern(std::string_view name);

// The options of `dustdome render` that decide what files a frame produces.
struct OutputSettings {
    std::filesystem::path directory;  // --out; empty: the show's output.directory
    std::string pattern;              // --pattern; empty: the show's output.pattern
    std::optional<scene::QualityPreset> quality;  // --quality; empty: the show's
    std::optional<int> size;          // --size: domemaster edge in pixels; empty: the show's
    bool floatExr = false;            // --float: 32-bit EXR (else the show's exr_pixel_type)
    bool png = false;                 // --png: PNG previews too (also when the show asks)
    // --format: the files of each frame instead of the show's output.formats, with their depths
    // (the EXR is always written; exr-float makes it float, as --float does).
    std::vector<DeliveryFormat> formats;
    // --guides: the dome guides on the review files (8-bit PNG, JPEG; FrameFiles::guides), so
    // also on the contact sheet and the movie made from them; --resume checks that the review
    // files have them, or have not.
    bool guides = false;
};

// Where a show's frames go, resolved from the show and the options.
struct SequenceLayout {
    std::string showName;
    std::filesystem::path directory;
    std::string pattern;                     // checked by scene::checkFramePattern
    std::vector<scene::ImageFormat> formats; // Exr first, then the previews asked for
    // The show's output section (for framePath), with the EXR pixel type and the PNG and TIFF
    // depths that the options chose (--float, --format).
    scene::Output output;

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
// Per-frame invalidation (issue 20 item 3): a frame is rendered again when the evaluated scene
// state it was rendered from changed, not when anything in the show file did. The state is
// k_stampParameters' JSON (scene::toJson) less what does not reach the pixels: the show file's
// path, hash and frame range, and the output folder. Its hash covers dustdome's version too.
std::uint64_t frameStateHash(std::string_view parametersJson);
// k_stampParameters of a frame: the evaluated state as rendered, with the dome size and the
// quality the command gave (`--size`, `--quality`) in place of the show's (issue 20: a
// `--size 1024` render was stamped with the show's 2048).
std::string stampedParameters(scene::SceneState state, int domeSize, scene::QualityPreset quality);
// The keys whose values differ between two such JSON texts, as "camera.exposure" or
// "stars[1].position", in key order; at most `limit` (then "..." last).
std::vector<std::string> changedStateKeys(std::string_view before, std::string_view now,
                                          std::size_t limit = 4);

struct ExpectedFrame {
    int size = 0;                  // width = height
    std::string parameters;        // scene::toJson of the evaluated state (k_stampParameters)
    scene::QualityPreset quality = scene::QualityPreset::Preview;
    std::int64_t frame = 0;
    // Only for EXR files: 32-bit float channels (else half).
    scene::ExrPixelType exrPixelType = scene::ExrPixelType::Half;
    int pngBits = 8;    // only for PNG files
    int tiffBits = 16;  // only for TIFF files
    bool guides = false;  // only for review files (8-bit PNG, JPEG): drawn with the dome guides
};

// The expectation for `frame` of `show` rendered with `settings`.
ExpectedFrame expectedFrame(const timeline::Show& show, const OutputSettings& settings,
                            std::int64_t frame);

enum class FrameState { Complete = 0, Missing = 1, Invalid = 2 };

struct FrameInspection {
    FrameState state = FrameState::Missing;
    std::string reason;  // empty when Complete; says what is wrong otherwise
};

// The stamps of a TIFF (its ImageDescription) or a JPEG (its COM markers): one JSON object of
// the keys and string values a PNG holds as tEXt chunks. stampsFromText gives nothing for a text
// that is not such an object.
std::string stampsAsText(const std::map<std::string, std::string>& stamps);
std::map<std::string, std::string> stampsFromText(std::string_view text);

// Checks one frame file (EXR, PNG, TIFF or JPEG, by extension) without trusting its name:
// Missing when there is no file; Invalid (with the reason) when its header cannot be read, it is
// truncated, its size, channels (R, G, B, A for an EXR), pixel type or bit depth differ, or its
// stamps name another frame, show hash or quality; otherwise Complete. Never throws for a bad
// file.
FrameInspection inspectFrame(const std::filesystem::path& path, const ExpectedFrame& expected);

// The first file of the frame that is not Complete (Missing before Invalid in file order), or
// Complete when every file of the frame is.
FrameInspection inspectFrameFiles(const SequenceLayout& layout, const ExpectedFrame& expected);

std::string_view toString(FrameState s);

// ---- One render per frame, inside its output folder (issue 18) ----

// A render's claim on its frames in their output folder, held from before the first frame is
// inspected (--resume) until the render ends. Two renders of overlapping frames into one folder
// ran at once and the last writer won; now the second is refused, naming the first (its process,
// host and start). Renders of disjoint frames, as a farm's tasks are, run side by side.
//
// The claims live in DIR/.dustdome/: "claims.lock" serializes taking a claim (a flock(2) held
// for milliseconds), and each live render holds a flock on its "claim-HOST-PID-N" file, which
// lists its frames. A claim whose lock is free belongs to a render that is gone (killed, or
// its machine lost) and is removed. flock works across NFS clients on Linux; a folder whose file
// system has no locks gets no claim (noted on the log).
//
// Taking the claim also removes what a killed render left of the claimed frames: AtomicFile
// temporaries ("NAME.tmp-PID-N") of the claimed frames' files and of the contact sheet. No other
// live render may write those files, so whoever wrote them is gone.
class OutputClaim {
public:
    OutputClaim(const SequenceLayout& layout, const std::vector<std::int64_t>& sortedFrames,
                bool contactSheet);
    ~OutputClaim();
    OutputClaim(const OutputClaim&) = delete;
    OutputClaim& operator=(const OutputClaim&) = delete;

    bool held() const { return m_fd >= 0; }
    std::size_t removedTemporaries() const { return m_removed; }

private:
    std::filesystem::path m_file;
    int m_fd = -1;
    std::size_t m_removed = 0;
};

// The frame whose file (in `layout`, relative to its directory) is `relativePath`, if any.
std::optional<std::int64_t> frameOfFile(const SequenceLayout& layout,
                                        const std::string& relativePath);

// The thumbnail edge of a contact sheet of `frames` frames of a `domeSize` dome: 4096 pixels
// across the sheet's columns (ceil(sqrt(frames))), between 32 and 256, never above the dome.
int contactThumbnailSize(std::size_t frames, int domeSize);

// ---- The memory a render needs, checked before anything is allocated (issue 18) ----

// What one render holds at its peak, estimated from the evaluated scene and the options. The
// terms and where each comes from are in docs/rendering-shows.md ("Memory"); a term is 0 when
// it does not apply. Star depths count every star as its own grid (stars at one position share
// theirs, so this can only overestimate).
struct RenderMemory {
    std::uint64_t dust = 0;        // the dust grid and its pyramid levels (float32)
    std::uint64_t starDepths = 0;  // one float32 grid per star and level
    std::uint64_t emission = 0;    // RGB float32
    std::uint64_t gpuCopies = 0;   // the GL textures of the above (llvmpipe keeps them in memory)
    std::uint64_t litVolume = 0;   // the baked source at level 0 (docs/rendering.md "The lit volume")
    // The object-space multiple scattering: each star's solution, their sum and its GL copy
    std::uint64_t multipleScattering = 0;
    std::uint64_t cubeFaces = 0;   // RGBA float32 faces, their multires levels, GL targets
    std::uint64_t domemaster = 0;  // the resampled, colour-converted and encoded frame
    std::uint64_t contactSheet = 0;
    std::uint64_t process = 0;  // libraries, Mesa, OCIO, tables
    bool dustSizeKnown = true;  // false: a VDB that records no size (probeVolume)
    std::uint64_t total() const;
    std::string describe() const;  // "dust 9.1 MiB, star depths ..., ..."
};

struct RenderMemoryInputs {
    OutputSettings output;
    int faceSize = 0;        // --face-size; 0: full resolution
    std::size_t frames = 0;  // the frames the render will deliver (for the contact sheet)
    bool contactSheet = false;
    bool gpu = true;  // GL textures are counted
};

RenderMemory estimateRenderMemory(const timeline::Show& show, const RenderMemoryInputs& inputs);

// Throws dustdome::Error when the estimate exceeds the budget, e.g. "this render needs about
// 183.0 GiB (dust ..., ...), more than the memory budget of 11.7 GiB; ...".
void checkRenderMemory(const RenderMemory& need, std::uint64_t budgetBytes);

}  // namespace dustdome::sequence
