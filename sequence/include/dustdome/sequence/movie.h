#pragma once
// Review movies (issue 20 item 7): a sequence's display-referred previews (PNG) encoded to an
// H.264 MP4 by FFmpeg's command-line tool (Debian's ffmpeg package), for review on a screen or a
// dome's playback server. Not a delivery: the EXR (or the PNG/TIFF) sequence is.
#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

namespace dustdome::sequence {

struct MovieOptions {
    std::vector<std::filesystem::path> frames;  // the previews, in playing order
    double fps = 30.0;
    std::filesystem::path out;  // .mp4
    int crf = 18;               // x264's constant rate factor: 18 is visually lossless (x264 docs)
};

// The ffmpeg on PATH ($DUSTDOME_FFMPEG first when set), or an empty path.
std::filesystem::path findFfmpeg();

// Encodes the frames, once all of them exist, to a temporary file beside `out` which is renamed
// onto it when ffmpeg succeeds (AtomicFile), so a half-written movie never has its name. Frames
// need not be numbered consecutively (--frames A-B:S): they are linked in playing order into a
// temporary folder first. H.264 (libx264), yuv420p (what players accept), the edges rounded
// down to even, +faststart. Throws dustdome::Error: no frames, a missing frame (named), no
// ffmpeg ("install Debian's ffmpeg package"), or ffmpeg's failure with the end of its log.
void encodeMovie(const MovieOptions& options);

// The PNG previews of a folder in frame order: the *.png files other than contact sheets
// (*.contact.png), ordered by the last run of digits in their names (frame numbers need not be
// zero-padded), then by name. Throws dustdome::Error when the folder is missing or has none.
std::vector<std::filesystem::path> previewFramesIn(const std::filesystem::path& folder);

}  // namespace dustdome::sequence
