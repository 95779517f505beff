#pragma once
// `dustdome farm submit` and `dustdome farm status` (docs/farm.md): a show as a Slurm job array,
// and what its output folder holds. The frames on disk are the truth about what is done, read
// with the same check `dustdome render --resume` uses (sequence::inspectFrameFiles), not the
// scheduler's memory.
#include "dustdome/farm/frame_set.h"
#include "dustdome/farm/resources.h"
#include "dustdome/farm/slurm.h"
#include "dustdome/sequence/frames.h"

#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

namespace dustdome::timeline {
class Show;
}

namespace dustdome::farm {

// The `dustdome render` options that a farm job passes on to every task. Those in `output`
// decide which files a frame is (status reads them the same way).
struct RenderSettings {
    sequence::OutputSettings output;  // --out --pattern --quality --size --float --png
    bool cpu = false;                 // --cpu
    bool allowCpuFallback = false;    // --allow-cpu-fallback
    int faceSize = 0;                 // --face-size; 0: the render's default
    std::filesystem::path ocio;       // --ocio; empty: $OCIO or the built-in config
};

// The render options as arguments (without --frames, --resume and --out, which the script adds).
std::vector<std::string> renderArguments(const RenderSettings& settings);

struct FarmStatus {
    sequence::SequenceLayout layout;  // directory made absolute
    FrameSet frames;                  // those asked about
    FrameSet complete, missing, invalid;
    std::vector<std::pair<std::int64_t, std::string>> invalidReasons;  // per invalid frame

    bool done() const { return missing.empty() && invalid.empty(); }
    FrameSet todo() const;  // missing and invalid
};

// Inspects every frame of `frames` (all of the show's when empty).
FarmStatus farmStatus(const timeline::Show& show, const sequence::OutputSettings& output,
                      const FrameSet& frames = {});

// The text `dustdome farm status` prints: the counts and compressed ranges, then up to
// maxReasons invalid frames with what is wrong with them.
std::string formatStatus(const FarmStatus& status, std::size_t maxReasons = 20);

struct SubmitOptions {
    RenderSettings render;
    std::string frames;        // --frames as `dustdome render` reads it; empty: the whole show
    std::int64_t chunk = 0;    // --chunk: frames per task (required, >= 1)
    bool missingOnly = false;  // --missing-only: only frames that status finds missing/invalid
    std::string partition;     // --partition
    std::optional<int> cpus;   // --cpus; default estimateResources
    std::string memory;        // --mem: "4096", "4096M", "4G"; default estimateResources
    int gpus = 0;              // --gpus
    std::string time;          // --time in a Slurm format; default estimateResources
    int throttle = 0;          // --throttle K: at most K tasks at once
    std::filesystem::path
        cacheDir;  // --cache-dir; default $DUSTDOME_CACHE_DIR, else <out>/farm/cache
    std::filesystem::path dustdome;  // the executable the nodes run (absolute)
};

// "4096" and "4096M" are MiB, "4G" GiB, "1T" TiB (as sbatch --mem reads them). Throws
// dustdome::Error naming the option and the value otherwise.
std::uint64_t parseMemoryMiB(const std::string& text);

struct FarmPlan {
    FarmJob job;
    ResourceEstimate estimate;         // the defaults that were derived from the show
    std::optional<FarmStatus> status;  // with --missing-only: what was found
};

// Everything `submit` decides before writing the script. showFile is the show as given on the
// command line (made absolute). An empty job.frames means there is nothing to do (--missing-only
// on a complete sequence).
FarmPlan planFarmJob(const timeline::Show& show, const std::filesystem::path& showFile,
                     const SubmitOptions& options);

}  // namespace dustdome::farm
