// dustdome render (a show as a domemaster sequence) and dustdome bench frame. Thin: the work is
// in sequence/ (docs/rendering-shows.md).
#include "commands.h"

#include "dustdome/base/check.h"
#include "dustdome/base/embedded_file.h"
#include "dustdome/base/error.h"
#include "dustdome/sequence/frame_bench.h"
#include "dustdome/sequence/movie.h"
#include "dustdome/sequence/sequence.h"
#include "dustdome/timeline/show.h"
#include "dustdome/volumes/grid.h"

#include <cstdio>
#include <memory>
#include <optional>
#include <string>

namespace dustdome::embedded_shows {
std::span<const EmbeddedFile> embeddedFiles();  // shows/default.yaml (tools/CMakeLists.txt)
}

namespace dustdome::tools {

namespace {

scene::QualityPreset qualityFromName(const std::string& q) {
    if (const auto preset = scene::qualityPresetFromString(q)) return *preset;
    throw Error("--quality must be draft, preview, final or reference (got '" + q + "')");
}

struct RenderArgs {
    std::string show;
    std::string frames;
    std::string quality;
    std::string out;
    std::string pattern;
    std::string ocio;
    std::string formats;  // --format
    std::string naming;   // --naming
    std::string movie;    // --movie
    std::string codec = "h264";
    std::string burnIn;   // --burn-in frame,timecode
    int size = 0;
    int faceSize = 0;
    double memoryBudgetGiB = 0;
    bool resume = false, floatExr = false, png = false, contactSheet = false, cpu = false,
         allowCpuFallback = false, quiet = false, exactSource = false, guides = false;
};

// --burn-in: "frame", "timecode" or both, comma-separated (empty: none).
void parseBurnIn(const std::string& text, bool& frame, bool& timecode) {
    frame = timecode = false;
    if (text.empty()) return;
    std::size_t start = 0;
    while (start <= text.size()) {
        std::size_t comma = text.find(',', start);
        if (comma == std::string::npos) comma = text.size();
        const std::string item = text.substr(start, comma - start);
        if (item == "frame") frame = true;
        else if (item == "timecode") timecode = true;
        else throw Error("--burn-in '" + text + "': unknown item '" + item + "' (known: frame, timecode)");
        start = comma + 1;
    }
}

void runRender(const RenderArgs& a, CommandContext& ctx) {
    const timeline::Show show = timeline::Show::load(a.show);
    sequence::RenderOptions o;
    if (!a.frames.empty()) o.frames = sequence::parseFrameRanges(a.frames);
    if (!a.quality.empty()) o.output.quality = qualityFromName(a.quality);
    if (!a.out.empty()) o.output.directory = a.out;
    o.output.pattern = a.pattern;
    if (!a.naming.empty()) {
        if (!a.pattern.empty())
            throw Error("--naming " + a.naming + " and --pattern both name the files; give one");
        o.output.pattern = sequence::namingPattern(a.naming);
    }
    if (!a.formats.empty()) o.output.formats = sequence::parseDeliveryFormats(a.formats);
    if (a.size > 0) o.output.size = a.size;
    o.output.floatExr = a.floatExr;
    o.output.png = a.png;
    o.output.guides = a.guides;
    o.resume = a.resume;
    o.contactSheet = a.contactSheet;
    if (!a.movie.empty()) {
        o.movie = a.movie;
        o.output.png = true;  // the movie is made from the PNG previews
    }
    o.movieCodec = sequence::parseMovieCodec(a.codec);
    parseBurnIn(a.burnIn, o.burnFrameNumber, o.burnTimecode);
    if ((a.codec != "h264" || !a.burnIn.empty()) && a.movie.empty())
        throw Error("--codec and --burn-in apply to the review movie: give --movie FILE");
    o.cpu = a.cpu;
    o.allowCpuFallback = a.allowCpuFallback;
    o.exactSource = a.exactSource;
    o.quiet = a.quiet;
    o.faceSize = a.faceSize;
    if (!a.ocio.empty()) o.ocio = a.ocio;
    if (a.memoryBudgetGiB > 0)
        volumes::MemoryBudget::setSystem(std::uint64_t(a.memoryBudgetGiB * 1073741824.0));

    sequence::installStopHandlers();
    const sequence::SequenceReport r = sequence::renderSequence(show, o);
    const sequence::FrameTimings m = sequence::medianTimings(r.timings);
    std::printf("%s: %zu frames rendered, %zu already complete, into %s\n", show.info().name.c_str(),
                r.rendered.size(), r.skipped.size(), r.layout.directory.string().c_str());
    if (!r.timings.empty())
        std::printf("median seconds per frame (%s): prepare %.3f, ray-casting %.3f, resampling %.3f, "
                    "color %.3f, writing %.3f, total %.3f\n",
                    r.usedGpu ? "GPU" : "CPU", m.prepare, m.rayCasting, m.resampling, m.color,
                    m.writing, m.total());
    if (!r.contactSheet.empty()) std::printf("contact sheet: %s\n", r.contactSheet.string().c_str());
    if (!r.movie.empty()) std::printf("movie: %s\n", r.movie.string().c_str());
    if (r.interrupted) {
        std::fprintf(stderr,
                     "dustdome: interrupted: %zu frames complete, the rest not started (no partial "
                     "frame was left); run again with --resume to finish\n",
                     r.rendered.size() + r.skipped.size());
        ctx.exitCode = k_exitInterrupted;
    }
}

}  // namespace

void addSequenceCommands(CLI::App& app, CLI::App& bench, CommandContext& ctx) {
    auto a = std::make_shared<RenderArgs>();
    auto* r = app.add_subcommand("render", "Render a show as a numbered domemaster sequence (EXR; PNG, TIFF, JPEG previews)");
    r->add_option("show", a->show, "the show file")->required()->check(CLI::ExistingFile);
    r->add_option("--frames", a->frames, "frames to render: N, A-B or A-B,C-D (default: the whole show)");
    r->add_option("--quality", a->quality, "draft, preview, final or reference (default: the show's)")
        ->check(CLI::IsMember({"draft", "preview", "final", "reference"}));
    r->add_option("--out", a->out, "output folder (default: the show's output.directory)");
    r->add_option("--pattern", a->pattern,
                  "file pattern with {show}, {frame} or {frame:0Nd}, {ext} (default: the show's "
                  "output.pattern, \"{show}.{frame:05d}.{ext}\")");
    r->add_option("--size", a->size, "domemaster edge in pixels (default: the show's dome.size)")
        ->check(CLI::Range(16, 16384));
    r->add_option("--face-size", a->faceSize, "cube face size (default: full resolution for the dome)")
        ->check(CLI::Range(1, 16384));
    r->add_option("--memory-budget", a->memoryBudgetGiB,
                  "refuse a render needing more memory than this, in GiB (default: half the "
                  "physical memory; docs/rendering-shows.md)")
        ->check(CLI::PositiveNumber);
    r->add_flag("--resume", a->resume, "skip frames whose files are complete and valid; redo the rest");
    r->add_option("--format", a->formats,
                  "files per frame, comma-separated: exr, exr-float, png, png16, tiff, tiff16, "
                  "jpeg (default: the show's output.formats; the EXR is always written; 8-bit "
                  "files are dithered)");
    r->add_option("--naming", a->naming,
                  "a named file pattern instead of --pattern: imersa, {show}_{frame:05d}.{ext} "
                  "(Name_00001.png)")
        ->check(CLI::IsMember({"imersa"}));
    r->add_flag("--float", a->floatExr, "32-bit float EXR instead of half");
    r->add_flag("--guides", a->guides,
                "draw the dome guides (spring line, altitude circles, sweet spot, safe-action zone) "
                "on the review outputs: 8-bit PNG and JPEG previews, the contact sheet, the movie; "
                "never on the EXR, TIFF or 16-bit PNG deliveries");
    r->add_flag("--png", a->png, "also write display-referred PNG previews");
    r->add_flag("--contact-sheet", a->contactSheet,
                "also write {show}.contact.png, every frame as a labelled thumbnail with the dome rim");
    r->add_option("--movie", a->movie,
                  "also encode the PNG previews (implies --png) to this review movie with ffmpeg "
                  "(H.264 MP4, or --codec), at the show's fps, once every frame exists");
    r->add_option("--codec", a->codec,
                  "the movie's codec: h264 (MP4, default), hevc (MP4, libx265) or prores (MOV, "
                  "ProRes 422 HQ)")
        ->check(CLI::IsMember({"h264", "hevc", "prores"}));
    r->add_option("--burn-in", a->burnIn,
                  "burn into the movie's frames: frame, timecode (SMPTE at the show's fps) or "
                  "frame,timecode");
    r->add_option("--ocio", a->ocio, "a studio's OCIO config instead of $OCIO or the built-in one")
        ->check(CLI::ExistingFile);
    r->add_flag("--cpu", a->cpu, "the CPU ray-caster and resampler instead of the GPU");
    r->add_flag("--allow-cpu-fallback", a->allowCpuFallback,
                "render on the CPU when no GPU context can be made (default: an error)");
    r->add_flag("--exact-source", a->exactSource,
                "the exact per-sample source instead of the lit volume (docs/rendering.md)");
    r->add_flag("--quiet", a->quiet, "no progress output");
    r->callback([a, &ctx] { runRender(*a, ctx); });

    auto movie = std::make_shared<sequence::MovieOptions>();
    auto movieDir = std::make_shared<std::string>();
    auto* m = app.add_subcommand("movie", "Encode a folder's PNG previews to a review movie (H.264, HEVC or ProRes; ffmpeg)");
    m->add_option("dir", *movieDir, "the folder of PNG previews (dustdome render --png)")
        ->required()->check(CLI::ExistingDirectory);
    m->add_option("--out", movie->out, "the movie file (.mp4; .mov for prores)")->required();
    m->add_option("--fps", movie->fps, "frames per second (default 30)")->check(CLI::Range(0.001, 1000.0));
    m->add_option("--crf", movie->crf, "x264/x265 quality, 0-51, lower is better (default 18)")->check(CLI::Range(0, 51));
    auto movieCodec = std::make_shared<std::string>("h264");
    auto movieBurnIn = std::make_shared<std::string>();
    m->add_option("--codec", *movieCodec, "h264 (MP4, default), hevc (MP4) or prores (MOV)")
        ->check(CLI::IsMember({"h264", "hevc", "prores"}));
    m->add_option("--burn-in", *movieBurnIn,
                  "frame, timecode or frame,timecode (the frame number from each file's name)");
    m->callback([movie, movieDir, movieCodec, movieBurnIn] {
        movie->codec = sequence::parseMovieCodec(*movieCodec);
        parseBurnIn(*movieBurnIn, movie->burnFrameNumber, movie->burnTimecode);
        movie->frames = sequence::previewFramesIn(*movieDir);
        for (const auto& f : movie->frames)
            movie->frameNumbers.push_back(sequence::frameNumberInName(f).value_or(std::int64_t(movie->frameNumbers.size())));
        sequence::encodeMovie(*movie);
        std::printf("wrote %s (%zu frames at %g fps)\n", movie->out.string().c_str(),
                    movie->frames.size(), movie->fps);
    });

    auto bo = std::make_shared<sequence::FrameBenchOptions>();
    auto benchShow = std::make_shared<std::string>();
    auto presets = std::make_shared<std::vector<std::string>>();
    auto* b = bench.add_subcommand("frame", "Seconds per domemaster frame (1K, 2K, 4K x presets), split by phase");
    b->add_option("--show", *benchShow, "the show (default: the embedded default show)")
        ->check(CLI::ExistingFile);
    b->add_option("--sizes", bo->sizes, "domemaster sizes")->check(CLI::Range(16, 16384));
    b->add_option("--presets", *presets, "quality presets (default: draft preview final)")
        ->check(CLI::IsMember({"draft", "preview", "final"}));
    b->add_option("--repetitions", bo->repetitions, "timed frames per configuration (median)")
        ->check(CLI::Range(1, 100));
    b->add_option("--frame", bo->frame, "the show frame to start from");
    b->add_flag("--cpu", bo->cpu, "the CPU reference instead of the GPU");
    auto litOnly = std::make_shared<bool>(false);
    b->add_flag("--lit-only", *litOnly, "only the lit volume (not also the exact per-sample source)");
    b->add_flag("--compare-stars", bo->compareStars,
                "each configuration also with the stars drawn on the CPU (--cpu-stars), beside the GPU's drawing");
    b->callback([bo, benchShow, presets, litOnly] {
        bo->compareSources = !*litOnly;
        std::optional<timeline::Show> show;
        if (benchShow->empty()) {
            const EmbeddedFile* f = findEmbeddedFile(embedded_shows::embeddedFiles(), "default.yaml");
            DD_CHECK(f != nullptr);
            show.emplace(timeline::Show::parse(f->source, std::string(f->path) + " (embedded)",
                                               std::filesystem::current_path()));
        } else {
            show.emplace(timeline::Show::load(*benchShow));
        }
        if (!presets->empty()) {
            bo->presets.clear();
            for (const std::string& p : *presets) bo->presets.push_back(qualityFromName(p));
        }
        std::fputs(sequence::formatFrameBench(sequence::runFrameBench(*show, *bo)).c_str(), stdout);
    });

    auto so = std::make_shared<sequence::StarBenchOptions>();
    auto starShow = std::make_shared<std::string>();
    auto* sb = bench.add_subcommand("stars", "Seconds to draw stars on a domemaster (render::starImages), by size and count");
    sb->add_option("--show", *starShow, "the show whose dust and first star are used (default: the embedded default show)")
        ->check(CLI::ExistingFile);
    sb->add_option("--sizes", so->sizes, "domemaster sizes")->check(CLI::Range(16, 8192));
    sb->add_option("--stars", so->starCounts, "star counts")->check(CLI::Range(1, 100000));
    sb->add_option("--repetitions", so->repetitions, "timed runs per configuration (median)")->check(CLI::Range(1, 100));
    sb->add_option("--frame", so->frame, "the show frame");
    sb->callback([so, starShow] {
        std::optional<timeline::Show> show;
        if (starShow->empty()) {
            const EmbeddedFile* f = findEmbeddedFile(embedded_shows::embeddedFiles(), "default.yaml");
            DD_CHECK(f != nullptr);
            show.emplace(timeline::Show::parse(f->source, std::string(f->path) + " (embedded)",
                                               std::filesystem::current_path()));
        } else {
            show.emplace(timeline::Show::load(*starShow));
        }
        std::fputs(sequence::formatStarBench(sequence::runStarBench(*show, *so)).c_str(), stdout);
    });
}

}  // namespace dustdome::tools
