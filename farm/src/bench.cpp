#include "dustdome/farm/bench.h"

#include "dustdome/base/error.h"
#include "dustdome/farm/slurm.h"

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <thread>

namespace dustdome::farm {

namespace fs = std::filesystem;

double median(std::vector<double> v) {
    if (v.empty()) return 0.0;
    std::sort(v.begin(), v.end());
    const std::size_t n = v.size();
    return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

double FarmBenchResult::perFrame() const {
    return (median(mFrames) - median(oneFrame)) / double(std::max(1, framesPerTask - 1));
}
double FarmBenchResult::overhead() const {
    return median(oneFrame) - perFrame();
}
double FarmBenchResult::throughputOne() const {
    return 2.0 * framesPerTask / median(oneTask);
}
double FarmBenchResult::throughputTwo() const {
    return 2.0 * framesPerTask / median(twoTasks);
}

namespace {

struct Renders {
    const FarmBenchOptions& o;
    int run = 0;

    std::vector<std::string> argv(int first, int last) {
        const fs::path out = o.work / ("run-" + std::to_string(run++));
        return {o.dustdome.string(),
                "render",
                o.show.string(),
                "--frames",
                std::to_string(first) + "-" + std::to_string(last),
                "--out",
                out.string(),
                "--size",
                std::to_string(o.size),
                "--quality",
                o.quality,
                "--quiet"};
    }
};

void check(const ProcessResult& r, const std::vector<std::string>& argv) {
    if (r.exitCode != 0) {
        std::string cmd;
        for (const std::string& a : argv) cmd += (cmd.empty() ? "" : " ") + a;
        throw Error("bench farm: '" + cmd + "' failed (exit " + std::to_string(r.exitCode) +
                    "): " + r.err);
    }
}

// Wall seconds of the renders, run concurrently (one thread waits for each process). Each gets
// LP_NUM_THREADS = its share of the hardware threads, as the farm script sets it from
// SLURM_CPUS_PER_TASK, unless splitThreads is off (then llvmpipe uses every core in each).
double timeConcurrently(const std::vector<std::vector<std::string>>& argvs,
                        bool splitThreads = true) {
    const unsigned hw = std::max(1u, std::thread::hardware_concurrency());
    if (splitThreads)
        ::setenv("LP_NUM_THREADS",
                 std::to_string(std::max<std::size_t>(1, hw / argvs.size())).c_str(), 1);
    else
        ::unsetenv("LP_NUM_THREADS");
    std::vector<ProcessResult> results(argvs.size());
    const auto t0 = std::chrono::steady_clock::now();
    std::vector<std::thread> threads;
    for (std::size_t i = 0; i < argvs.size(); ++i)
        threads.emplace_back([&, i] { results[i] = runProcess(argvs[i]); });
    for (auto& t : threads) t.join();
    const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    for (std::size_t i = 0; i < argvs.size(); ++i) check(results[i], argvs[i]);
    return s;
}

}  // namespace

FarmBenchResult runFarmBench(const FarmBenchOptions& o) {
    if (o.framesPerTask < 2) throw Error("bench farm: --frames-per-task must be at least 2");
    if (o.repetitions < 1) throw Error("bench farm: --repetitions must be at least 1");
    std::error_code ec;
    fs::remove_all(o.work, ec);
    fs::create_directories(o.work);
    // The tasks share one warm cache, as on a farm after the first task.
    ::setenv("DUSTDOME_CACHE_DIR", o.cacheDir.c_str(), 1);
    Renders r{o};
    const int m = o.framesPerTask;
    timeConcurrently({r.argv(0, 0)});  // warms the cache and the file system
    FarmBenchResult res;
    res.framesPerTask = m;
    res.hardwareThreads = std::thread::hardware_concurrency();
    // Interleaved, so that a change in the machine's load touches every measurement alike.
    for (int i = 0; i < o.repetitions; ++i) {
        res.oneFrame.push_back(timeConcurrently({r.argv(0, 0)}));
        res.mFrames.push_back(timeConcurrently({r.argv(0, m - 1)}));
        res.oneTask.push_back(timeConcurrently({r.argv(0, 2 * m - 1)}, o.splitThreads));
        res.twoTasks.push_back(
            timeConcurrently({r.argv(0, m - 1), r.argv(m, 2 * m - 1)}, o.splitThreads));
    }
    fs::remove_all(o.work, ec);
    return res;
}

std::string formatFarmBench(const FarmBenchResult& r, const FarmBenchOptions& o) {
    auto list = [](const std::vector<double>& v) {
        std::string s;
        for (double x : v) {
            char b[32];
            std::snprintf(b, sizeof b, "%s%.2f", s.empty() ? "" : ", ", x);
            s += b;
        }
        return s;
    };
    char buf[2048];
    std::snprintf(
        buf, sizeof buf,
        "bench farm: %s at %d^2, %s, M = %d frames per task, %d repetitions, %u hardware threads, "
        "LP_NUM_THREADS %s\n"
        "1-frame chunk:              median %.2f s (%s)\n"
        "%d-frame chunk:              median %.2f s (%s)\n"
        "per frame (T_M - T_1)/(M-1): %.3f s\n"
        "per-chunk overhead T_1 - t:  %.2f s (start-up, GL context, volume, cache loading)\n"
        "1 task,  %2d frames:          median %.2f s (%s): %.3f frames/s\n"
        "2 tasks, %2d frames each:     median %.2f s (%s): %.3f frames/s (x%.2f)\n",
        o.show.filename().c_str(), o.size, o.quality.c_str(), r.framesPerTask, o.repetitions,
        r.hardwareThreads, o.splitThreads ? "= threads / concurrent tasks" : "unset",
        median(r.oneFrame), list(r.oneFrame).c_str(), r.framesPerTask, median(r.mFrames),
        list(r.mFrames).c_str(), r.perFrame(), r.overhead(), 2 * r.framesPerTask, median(r.oneTask),
        list(r.oneTask).c_str(), r.throughputOne(), r.framesPerTask, median(r.twoTasks),
        list(r.twoTasks).c_str(), r.throughputTwo(), r.throughputTwo() / r.throughputOne());
    return buf;
}

}  // namespace dustdome::farm
