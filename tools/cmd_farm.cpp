// dustdome farm submit / status: a show on a Slurm cluster (docs/farm.md). Thin: the work is in
// farm/ (dustdome_farm).
#include "commands.h"

#include "dustdome/base/atomic_file.h"
#include "dustdome/base/error.h"
#include "dustdome/farm/bench.h"
#include "dustdome/farm/farm.h"
#include "dustdome/optics/table_cache.h"
#include "dustdome/timeline/show.h"

#include <unistd.h>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <string>

namespace dustdome::tools {

namespace {

namespace fs = std::filesystem;

// The `dustdome render` options a farm command shares with render (they decide the files).
struct RenderFlags {
    std::string out, pattern, quality, ocio;
    int size = 0, faceSize = 0;
    bool floatExr = false, png = false, cpu = false, allowCpuFallback = false;

    void add(CLI::App* c, bool renderOnly) {
        c->add_option("--out", out, "output folder (default: the show's output.directory)");
        c->add_option("--pattern", pattern, "file pattern, as for dustdome render");
        c->add_option("--quality", quality, "draft, preview or final (default: the show's)")
            ->check(CLI::IsMember({"draft", "preview", "final"}));
        c->add_option("--size", size, "domemaster edge in pixels (default: the show's)")
            ->check(CLI::Range(16, 16384));
        c->add_flag("--float", floatExr, "32-bit float EXR frames");
        c->add_flag("--png", png, "PNG previews too");
        if (!renderOnly) return;
        c->add_option("--face-size", faceSize, "cube face size, passed to dustdome render")
            ->check(CLI::Range(1, 16384));
        c->add_option("--ocio", ocio, "a studio's OCIO config, passed to dustdome render")
            ->check(CLI::ExistingFile);
        c->add_flag("--cpu", cpu, "render on the CPU (nodes without GL)");
        c->add_flag("--allow-cpu-fallback", allowCpuFallback,
                    "render on the CPU on nodes where no GPU context can be made");
    }
    farm::RenderSettings settings() const {
        farm::RenderSettings s;
        if (!out.empty()) s.output.directory = fs::absolute(out).lexically_normal();
        s.output.pattern = pattern;
        if (quality == "draft") s.output.quality = scene::QualityPreset::Draft;
        if (quality == "preview") s.output.quality = scene::QualityPreset::Preview;
        if (quality == "final") s.output.quality = scene::QualityPreset::Final;
        if (size > 0) s.output.size = size;
        s.output.floatExr = floatExr;
        s.output.png = png;
        s.cpu = cpu;
        s.allowCpuFallback = allowCpuFallback;
        s.faceSize = faceSize;
        s.ocio = ocio;
        return s;
    }
};

struct SubmitArgs {
    std::string show;
    RenderFlags render;
    farm::SubmitOptions o;
    int cpus = 0;
    std::string sbatch = "sbatch";
    std::string dustdome;
    bool dryRun = false;
};

fs::path thisExecutable() {
    std::error_code ec;
    fs::path p = fs::read_symlink("/proc/self/exe", ec);
    if (ec)
        throw Error("cannot find the dustdome executable (/proc/self/exe): " + ec.message() +
                    "; give --dustdome PATH");
    return p;
}

void runSubmit(SubmitArgs& a) {
    const timeline::Show show = timeline::Show::load(a.show);
    farm::SubmitOptions o = a.o;
    o.render = a.render.settings();
    if (a.cpus > 0) o.cpus = a.cpus;
    o.dustdome =
        a.dustdome.empty() ? thisExecutable() : fs::absolute(a.dustdome).lexically_normal();
    const farm::FarmPlan plan = farm::planFarmJob(show, a.show, o);
    if (plan.status) std::fputs(farm::formatStatus(*plan.status, 5).c_str(), stderr);
    if (plan.job.frames.empty()) {
        std::printf("nothing to submit: every selected frame is complete\n");
        return;
    }
    const std::string script = farm::slurmBatchScript(plan.job);
    const std::size_t tasks = plan.job.chunks().size();
    if (tasks > 1000)
        std::fprintf(stderr,
                     "dustdome: note: %zu array tasks; Slurm's default MaxArraySize allows "
                     "indices up to 1000 only: use a larger --chunk if sbatch refuses\n",
                     tasks);
    if (a.dryRun) {
        std::fputs(script.c_str(), stdout);
        return;
    }
    const fs::path path = farm::batchScriptPath(plan.job);
    writeFileAtomically(path, script);
    std::error_code ec;
    fs::create_directories(plan.job.logDir, ec);  // sbatch opens the task logs there
    if (ec) throw Error("cannot create '" + plan.job.logDir.string() + "': " + ec.message());
    fs::create_directories(plan.job.cacheDir, ec);
    const std::string id = farm::submitBatchScript(path, a.sbatch);
    std::printf("submitted job %s: %zu task(s) of at most %lld frame(s), frames %s\n", id.c_str(),
                tasks, static_cast<long long>(plan.job.framesPerChunk),
                plan.job.frames.str().c_str());
    std::printf("script: %s\nlogs:   %s\nframes: %s\n", path.string().c_str(),
                plan.job.logDir.string().c_str(), plan.job.outputDir.string().c_str());
}

struct StatusArgs {
    std::string show, frames;
    RenderFlags render;
};

void runStatus(const StatusArgs& a, CommandContext& ctx) {
    const timeline::Show show = timeline::Show::load(a.show);
    const farm::RenderSettings s = a.render.settings();
    farm::FrameSet frames;
    if (!a.frames.empty())
        frames = farm::FrameSet::of(sequence::selectFrames(sequence::parseFrameRanges(a.frames),
                                                           show.firstFrame(), show.lastFrame()));
    const farm::FarmStatus st = farm::farmStatus(show, s.output, frames);
    std::fputs(farm::formatStatus(st).c_str(), stdout);
    if (!st.done()) ctx.exitCode = k_exitIncomplete;  // docs/farm.md: 3 = incomplete, 1 = error
}

}  // namespace

void addFarmCommands(CLI::App& app, CLI::App& bench, CommandContext& ctx) {
    auto* farmCmd = app.add_subcommand(
        "farm", "Render a show on a Slurm cluster: job arrays over frame chunks (docs/farm.md)");
    farmCmd->require_subcommand(1);

    auto sa = std::make_shared<SubmitArgs>();
    auto* s = farmCmd->add_subcommand(
        "submit", "Write a Slurm job-array script for a show and submit it with sbatch");
    s->add_option("show", sa->show, "the show file (on a filesystem every node sees)")
        ->required()
        ->check(CLI::ExistingFile);
    s->add_option("--chunk", sa->o.chunk, "frames per array task")
        ->required()
        ->check(CLI::Range(1, 1000000));
    s->add_option("--frames", sa->o.frames,
                  "frames to render: N, A-B or A-B,C-D (default: the whole show)");
    s->add_flag("--missing-only", sa->o.missingOnly,
                "only the frames that farm status finds missing or invalid");
    s->add_flag("--dry-run", sa->dryRun, "print the script instead of writing and submitting it");
    s->add_option("--partition", sa->o.partition, "Slurm partition (default: the cluster's)");
    s->add_option("--cpus", sa->cpus, "CPUs per task (default: 4)")->check(CLI::Range(1, 4096));
    s->add_option("--mem", sa->o.memory,
                  "memory per task: MiB, or with M, G, T (default: estimated from the show)");
    s->add_option("--gpus", sa->o.gpus, "GPUs per task, as --gres=gpu:G (default: 0)")
        ->check(CLI::Range(0, 64));
    s->add_option("--time", sa->o.time,
                  "time limit per task in a Slurm format (default: estimated from the show)");
    s->add_option("--throttle", sa->o.throttle, "at most K tasks at once (--array=...%K)")
        ->check(CLI::Range(0, 100000));
    s->add_option("--cache-dir", sa->o.cacheDir,
                  "shared cache folder (default: $DUSTDOME_CACHE_DIR, else OUT/farm/cache)");
    s->add_option("--sbatch", sa->sbatch, "the sbatch to run")->capture_default_str();
    s->add_option("--dustdome", sa->dustdome,
                  "the dustdome executable on the nodes (default: this one)");
    sa->render.add(s, true);
    s->callback([sa] { runSubmit(*sa); });

    auto st = std::make_shared<StatusArgs>();
    auto* t = farmCmd->add_subcommand(
        "status",
        "Which frames of a show are complete, missing or invalid (exit 3 if any are not complete)");
    t->add_option("show", st->show, "the show file")->required()->check(CLI::ExistingFile);
    t->add_option("--frames", st->frames, "frames to check (default: the whole show)");
    st->render.add(t, false);
    t->callback([st, &ctx] { runStatus(*st, ctx); });

    auto bo = std::make_shared<farm::FarmBenchOptions>();
    auto* b = bench.add_subcommand(
        "farm", "Per-chunk overhead of a farm task and throughput of 1 vs 2 concurrent tasks");
    bo->show = "shows/default.yaml";
    b->add_option("--show", bo->show, "the show (at least 2M frames)")
        ->check(CLI::ExistingFile)
        ->capture_default_str();
    b->add_option("--size", bo->size, "domemaster size of the renders")
        ->check(CLI::Range(16, 16384))
        ->capture_default_str();
    b->add_option("--quality", bo->quality, "quality of the renders")
        ->check(CLI::IsMember({"draft", "preview", "final"}))
        ->capture_default_str();
    b->add_option("--frames-per-task", bo->framesPerTask, "M: frames per task")
        ->check(CLI::Range(2, 1000))
        ->capture_default_str();
    b->add_option("--repetitions", bo->repetitions, "runs of each measurement (medians)")
        ->check(CLI::Range(1, 100))
        ->capture_default_str();
    b->add_flag("!--no-split-threads", bo->splitThreads,
                "leave LP_NUM_THREADS unset (each task's llvmpipe uses every core)");
    b->add_option("--cache-dir", bo->cacheDir,
                  "the tasks' cache (default: $DUSTDOME_CACHE_DIR or the user cache)");
    b->callback([bo] {
        bo->dustdome = thisExecutable();
        bo->show = fs::absolute(bo->show);
        if (bo->cacheDir.empty()) bo->cacheDir = optics::defaultCacheDirectory();
        bo->cacheDir = fs::absolute(bo->cacheDir);
        bo->work =
            fs::temp_directory_path() / ("dustdome-bench-farm-" + std::to_string(::getpid()));
        std::fputs(farm::formatFarmBench(farm::runFarmBench(*bo), *bo).c_str(), stdout);
    });
}

}  // namespace dustdome::tools
