#pragma once
// A show as a Slurm job array (docs/farm.md): one task per chunk of frames, each running
// `dustdome render SHOW --frames a-b --resume --out DIR`, so that a task that is killed or
// requeued redoes only the frames it had not finished.
#include "dustdome/farm/frame_set.h"

#include <cstdint>
#include <filesystem>
#include <string>
#include <string_view>
#include <vector>

namespace dustdome::farm {

struct SlurmRequest {
    std::string partition;        // empty: the cluster's default
    int cpus = 1;                 // --cpus-per-task
    std::uint64_t memoryMiB = 0;  // --mem (per node, one task per node share); 0: none asked
    int gpus = 0;                 // --gres=gpu:G when > 0
    std::string time;             // --time in any Slurm format; empty: the partition's default
    int throttle = 0;             // at most this many tasks at once (--array=...%K); 0: no limit
};

struct FarmJob {
    std::string showName;             // names the job ("dustdome-<name>") and the script
    std::filesystem::path dustdome;   // the executable the nodes run (absolute)
    std::filesystem::path show;       // the show file (absolute; on the shared filesystem)
    std::filesystem::path outputDir;  // where frames go (absolute; shared)
    std::filesystem::path cacheDir;   // $DUSTDOME_CACHE_DIR of the tasks (absolute; shared)
    std::filesystem::path logDir;     // one log per task (absolute; shared)
    std::vector<std::string>
        renderOptions;                // more `dustdome render` options ("--quality", "draft")
    FrameSet frames;                  // all frames of the job
    std::int64_t framesPerChunk = 1;  // --chunk
    SlurmRequest request;
    std::string note;  // comment lines for the script's header (may be empty)

    // frames.chunks(framesPerChunk): the task list, task i renders chunks()[i].
    std::vector<FrameSet> chunks() const { return frames.chunks(framesPerChunk); }
    // Throws dustdome::Error for what Slurm or the script could not carry (relative or
    // whitespace paths, an empty frame set, a chunk < 1, negative resources).
    void validate() const;
};

// The batch script. A job over one contiguous run computes each task's range from
// SLURM_ARRAY_TASK_ID arithmetically; any other frame set (--missing-only) lists the chunks, each
// as one --frames list ("2,5-7"). Each task runs one `dustdome render ... --resume`.
std::string slurmBatchScript(const FarmJob& job);

// Where `dustdome farm submit` writes the script: <outputDir>/farm/<showName>.sbatch.
std::filesystem::path batchScriptPath(const FarmJob& job);

// The job id from sbatch's output: "123", "123;cluster" (--parsable) or
// "Submitted batch job 123". Throws dustdome::Error quoting the output when there is none.
std::string parseSbatchJobId(std::string_view sbatchStdout);

// A quoted word for bash: 'it'\''s'.
std::string shellQuote(std::string_view s);

// Runs a program (searched in PATH) and captures its output. Throws dustdome::Error when it
// cannot be started.
struct ProcessResult {
    int exitCode = -1;  // 128 + signal when killed by one
    std::string out, err;
};
ProcessResult runProcess(const std::vector<std::string>& argv);

// sbatch [extra...] SCRIPT: the job id. Throws dustdome::Error with sbatch's message on failure.
std::string submitBatchScript(const std::filesystem::path& script,
                              const std::string& sbatch = "sbatch");

}  // namespace dustdome::farm
