#include "dustdome/farm/farm.h"

#include "dustdome/base/error.h"
#include "dustdome/timeline/show.h"

#include <algorithm>
#include <cctype>
#include <charconv>
#include <cstdlib>
#include <system_error>

namespace dustdome::farm {

namespace fs = std::filesystem;

std::vector<std::string> renderArguments(const RenderSettings& s) {
    std::vector<std::string> a;
    if (s.output.quality)
        a.insert(a.end(), {"--quality", std::string(scene::toString(*s.output.quality))});
    if (!s.output.pattern.empty()) a.insert(a.end(), {"--pattern", s.output.pattern});
    if (s.output.size) a.insert(a.end(), {"--size", std::to_string(*s.output.size)});
    if (s.output.floatExr) a.push_back("--float");
    if (s.output.png) a.push_back("--png");
    if (s.cpu) a.push_back("--cpu");
    if (s.allowCpuFallback) a.push_back("--allow-cpu-fallback");
    if (s.faceSize > 0) a.insert(a.end(), {"--face-size", std::to_string(s.faceSize)});
    if (!s.ocio.empty())
        a.insert(a.end(), {"--ocio", fs::absolute(s.ocio).lexically_normal().string()});
    return a;
}

FrameSet FarmStatus::todo() const {
    std::vector<std::int64_t> f = missing.frames();
    const std::vector<std::int64_t> i = invalid.frames();
    f.insert(f.end(), i.begin(), i.end());
    return FrameSet::of(std::move(f));
}

FarmStatus farmStatus(const timeline::Show& show, const sequence::OutputSettings& output,
                      const FrameSet& frames) {
    FarmStatus st;
    st.layout = sequence::sequenceLayout(show, output);
    st.layout.directory = fs::absolute(st.layout.directory).lexically_normal();
    st.frames = frames.empty() ? FrameSet::range(show.firstFrame(), show.lastFrame()) : frames;
    std::vector<std::int64_t> complete, missing, invalid;
    for (const std::int64_t f : st.frames.frames()) {
        const sequence::FrameInspection r =
            sequence::inspectFrameFiles(st.layout, sequence::expectedFrame(show, output, f));
        switch (r.state) {
            case sequence::FrameState::Complete:
                complete.push_back(f);
                break;
            case sequence::FrameState::Missing:
                missing.push_back(f);
                break;
            case sequence::FrameState::Invalid:
                invalid.push_back(f);
                st.invalidReasons.emplace_back(f, r.reason);
                break;
        }
    }
    st.complete = FrameSet::of(std::move(complete));
    st.missing = FrameSet::of(std::move(missing));
    st.invalid = FrameSet::of(std::move(invalid));
    return st;
}

std::string formatStatus(const FarmStatus& st, std::size_t maxReasons) {
    auto line = [](const char* what, const FrameSet& s) {
        std::string l = std::string(what) + std::to_string(s.count());
        if (!s.empty()) l += " (" + s.str() + ")";
        return l + "\n";
    };
    std::string out = "show '" + st.layout.showName + "': " + std::to_string(st.frames.count()) +
                      " frames (" + st.frames.str() + ") in " + st.layout.directory.string() + "\n";
    out += line("complete: ", st.complete);
    out += line("missing:  ", st.missing);
    out += line("invalid:  ", st.invalid);
    for (std::size_t i = 0; i < std::min(maxReasons, st.invalidReasons.size()); ++i)
        out += "  frame " + std::to_string(st.invalidReasons[i].first) + ": " +
               st.invalidReasons[i].second + "\n";
    if (st.invalidReasons.size() > maxReasons)
        out += "  ... and " + std::to_string(st.invalidReasons.size() - maxReasons) + " more\n";
    out += st.done() ? "the sequence is complete\n"
                     : "incomplete: `dustdome farm submit SHOW --missing-only` renders the rest\n";
    return out;
}

std::uint64_t parseMemoryMiB(const std::string& text) {
    const std::string bad =
        "--mem '" + text + "' is not a memory size (expected MiB such as 4096, or 4096M, 8G, 1T)";
    if (text.empty()) throw Error(bad);
    std::string digits = text;
    std::uint64_t scale = 1;
    const char unit = char(std::toupper(static_cast<unsigned char>(text.back())));
    if (unit == 'M' || unit == 'G' || unit == 'T') {
        digits.pop_back();
        scale = unit == 'M' ? 1 : unit == 'G' ? 1024 : 1024 * 1024;
    }
    std::uint64_t v = 0;
    const auto [end, ec] = std::from_chars(digits.data(), digits.data() + digits.size(), v);
    if (digits.empty() || ec != std::errc() || end != digits.data() + digits.size() || v == 0)
        throw Error(bad);
    return v * scale;
}

FarmPlan planFarmJob(const timeline::Show& show, const fs::path& showFile, const SubmitOptions& o) {
    if (o.chunk < 1)
        throw Error("--chunk must be at least 1 frame per task (got " + std::to_string(o.chunk) +
                    ")");
    const std::vector<std::int64_t> selected =
        sequence::selectFrames(o.frames.empty() ? std::vector<sequence::FrameRange>{}
                                                : sequence::parseFrameRanges(o.frames),
                               show.firstFrame(), show.lastFrame());
    FarmPlan plan;
    FarmJob& job = plan.job;
    job.frames = FrameSet::of(selected);
    const sequence::SequenceLayout layout = sequence::sequenceLayout(show, o.render.output);
    job.outputDir = fs::absolute(layout.directory).lexically_normal();
    if (o.missingOnly) {
        sequence::OutputSettings out = o.render.output;
        out.directory = job.outputDir;
        plan.status = farmStatus(show, out, job.frames);
        job.frames = plan.status->todo();
    }
    job.showName = show.info().name;
    job.show = fs::absolute(showFile).lexically_normal();
    job.dustdome = o.dustdome;
    job.logDir = job.outputDir / "farm" / "logs";
    if (!o.cacheDir.empty()) {
        job.cacheDir = fs::absolute(o.cacheDir).lexically_normal();
    } else if (const char* env = std::getenv("DUSTDOME_CACHE_DIR"); env && *env) {
        job.cacheDir = fs::absolute(env).lexically_normal();
    } else {
        job.cacheDir = job.outputDir / "farm" / "cache";
    }
    job.framesPerChunk = o.chunk;
    job.renderOptions = renderArguments(o.render);

    // Defaults from the show as it will be rendered (the --size and --quality it is given).
    scene::SceneState state = show.evaluateFrame(selected.front());
    if (o.render.output.size) state.dome.size = *o.render.output.size;
    if (o.render.output.quality) state.quality = *o.render.output.quality;
    std::uint64_t fileBytes = 0;
    if (state.nebula.dust.kind == scene::VolumeSourceKind::File) {
        std::error_code ec;
        fileBytes = fs::file_size(state.nebula.dust.file, ec);
        if (ec) fileBytes = 0;
    }
    plan.estimate = estimateResources(state, o.chunk, fileBytes);
    job.request.partition = o.partition;
    job.request.cpus = o.cpus.value_or(plan.estimate.cpus);
    job.request.memoryMiB = o.memory.empty() ? plan.estimate.memoryMiB : parseMemoryMiB(o.memory);
    job.request.gpus = o.gpus;
    job.request.time = o.time.empty() ? slurmTime(plan.estimate.timeMinutes) : o.time;
    job.request.throttle = o.throttle;
    job.note = "defaults from the show: " + plan.estimate.explanation;
    if (!job.frames.empty()) job.validate();
    return plan;
}

}  // namespace dustdome::farm
