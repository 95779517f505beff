#pragma once
// `dustdome bench farm` (docs/performance.md, "Farm"): what a farm task costs beyond its frames,
// and whether two tasks on one machine render more frames per second than one. Every figure is
// the wall-clock time of real `dustdome render` processes, as a job array runs them.
#include <filesystem>
#include <string>
#include <vector>

namespace dustdome::farm {

struct FarmBenchOptions {
    std::filesystem::path dustdome;  // the executable to run (absolute)
    std::filesystem::path show;
    std::filesystem::path work;      // scratch folder for the frames (removed afterwards)
    std::filesystem::path cacheDir;  // the tasks' $DUSTDOME_CACHE_DIR (warmed first)
    int size = 512;                  // --size of the renders
    std::string quality = "draft";
    int framesPerTask = 6;  // M; the show needs at least 2M frames
    int repetitions = 3;    // runs of each measurement (medians)
    // LP_NUM_THREADS = hardware threads / concurrent tasks, as the farm script sets it from
    // SLURM_CPUS_PER_TASK; off: unset, every task's llvmpipe uses every core.
    bool splitThreads = true;
};

struct FarmBenchResult {
    std::vector<double> oneFrame;  // wall seconds of 1-frame chunks
    std::vector<double> mFrames;   // wall seconds of M-frame chunks
    std::vector<double> oneTask;   // wall seconds of one task rendering 2M frames
    std::vector<double> twoTasks;  // wall seconds of two concurrent tasks of M frames each
    int framesPerTask = 0;
    unsigned hardwareThreads = 0;

    // t_frame = (T_M - T_1) / (M - 1); overhead = T_1 - t_frame (medians).
    double perFrame() const;
    double overhead() const;
    double throughputOne() const;  // frames per second: 2M / T(one task)
    double throughputTwo() const;  // 2M / T(two concurrent tasks)
};

double median(std::vector<double> v);

FarmBenchResult runFarmBench(const FarmBenchOptions& options);
std::string formatFarmBench(const FarmBenchResult& r, const FarmBenchOptions& options);

}  // namespace dustdome::farm
