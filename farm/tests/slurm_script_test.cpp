// Slurm batch scripts: the #SBATCH header, and what each array task actually runs, checked by
// running the script under bash with a stand-in for dustdome; sbatch's output; resources.
#include "dustdome/base/atomic_file.h"
#include "dustdome/farm/resources.h"
#include "dustdome/farm/slurm.h"

#include "dustdome/testing/error_of.h"
#include "dustdome/testing/scratch.h"

#include <gtest/gtest.h>

#include <sys/stat.h>
#include <unistd.h>

#include <filesystem>
#include <string>

namespace dustdome::farm {
namespace {

namespace fs = std::filesystem;
using testing::errorOf;

// A fresh folder per test (tests/support).
struct Scratch : testing::Scratch {
    explicit Scratch(const std::string& name) : testing::Scratch("farm", name) {}
};

void writeExecutable(const fs::path& p, const std::string& text) {
    writeFileAtomically(p, text);
    fs::permissions(p, fs::perms::owner_all | fs::perms::group_read | fs::perms::others_read);
}

FarmJob sampleJob(const fs::path& root) {
    FarmJob job;
    job.showName = "my show";
    job.dustdome = root / "bin" / "dustdome";
    job.show = root / "shows" / "it's.yaml";  // a quote in a path must survive the shell
    job.outputDir = root / "out";
    job.cacheDir = root / "cache";
    job.logDir = root / "out" / "farm" / "logs";
    job.frames = FrameSet::range(0, 9);
    job.framesPerChunk = 4;
    job.request.cpus = 2;
    job.request.memoryMiB = 768;
    job.request.time = "15";
    return job;
}

bool contains(const std::string& s, const std::string& what) {
    return s.find(what) != std::string::npos;
}

TEST(SlurmScript, HeaderRequestsTheArrayAndResources) {
    FarmJob job = sampleJob("/shared/p");
    job.request.partition = "render";
    job.request.gpus = 1;
    job.request.throttle = 2;
    const std::string s = slurmBatchScript(job);
    EXPECT_EQ(s.rfind("#!/bin/bash\n", 0), 0u);
    EXPECT_TRUE(contains(s, "\n#SBATCH --job-name=dustdome-my_show\n"));
    EXPECT_TRUE(contains(s, "\n#SBATCH --array=0-2%2\n"));  // 10 frames in chunks of 4: 3 tasks
    EXPECT_TRUE(contains(s, "\n#SBATCH --cpus-per-task=2\n"));
    EXPECT_TRUE(contains(s, "\n#SBATCH --mem=768M\n"));
    EXPECT_TRUE(contains(s, "\n#SBATCH --gres=gpu:1\n"));
    EXPECT_TRUE(contains(s, "\n#SBATCH --time=15\n"));
    EXPECT_TRUE(contains(s, "\n#SBATCH --partition=render\n"));
    EXPECT_TRUE(contains(s, "\n#SBATCH --output=/shared/p/out/farm/logs/%x-%A_%a.log\n"));
    EXPECT_TRUE(contains(s, "\nexport DUSTDOME_CACHE_DIR='/shared/p/cache'\n"));
    EXPECT_EQ(batchScriptPath(job), fs::path("/shared/p/out/farm/my show.sbatch"));
    // No throttle, GPU or partition: no such lines.
    const std::string plain = slurmBatchScript(sampleJob("/shared/p"));
    EXPECT_TRUE(contains(plain, "\n#SBATCH --array=0-2\n"));
    EXPECT_FALSE(contains(plain, "--gres"));
    EXPECT_FALSE(contains(plain, "--partition"));
}

TEST(SlurmScript, RejectsWhatSlurmCannotCarry) {
    FarmJob job = sampleJob("/shared/p");
    job.outputDir = "out";
    EXPECT_EQ(errorOf([&] { slurmBatchScript(job); }),
              "the output folder 'out' must be an absolute path");
    job = sampleJob("/shared/p");
    job.logDir = "/shared/my logs";
    EXPECT_EQ(
        errorOf([&] { slurmBatchScript(job); }),
        "the log folder '/shared/my logs' contains whitespace, which an #SBATCH --output line "
        "cannot carry; choose an output folder without spaces");
    job = sampleJob("/shared/p");
    job.framesPerChunk = 0;
    EXPECT_EQ(errorOf([&] { slurmBatchScript(job); }), "--chunk must be at least 1 frame (got 0)");
    job = sampleJob("/shared/p");
    job.frames = FrameSet();
    EXPECT_EQ(errorOf([&] { slurmBatchScript(job); }), "no frames to render");
    job = sampleJob("/shared/p");
    job.request.time = "1:00 x";
    EXPECT_EQ(errorOf([&] { slurmBatchScript(job); }),
              "'1:00 x' is not a valid Slurm value (whitespace or quotes)");
}

// Runs every array task of the script under bash with a stand-in dustdome that records its
// arguments, one line per call: what Slurm would run, without Slurm.
std::string runAllTasks(const FarmJob& job, const fs::path& dir) {
    const fs::path script = dir / "job.sbatch";
    writeFileAtomically(script, slurmBatchScript(job));
    std::string calls;
    for (std::size_t task = 0; task < job.chunks().size(); ++task) {
        const fs::path log = dir / ("calls-" + std::to_string(task) + ".txt");
        fs::remove(log);
        const std::string cmd = "cd " + shellQuote(dir.string()) +
                                " && SLURM_ARRAY_TASK_ID=" + std::to_string(task) +
                                " SLURM_CPUS_PER_TASK=2 CALLS=" + shellQuote(log.string()) +
                                " bash " + shellQuote(script.string()) + " > /dev/null";
        EXPECT_EQ(std::system(cmd.c_str()), 0) << cmd;
        calls += "task " + std::to_string(task) + "\n" + readFile(log);
    }
    return calls;
}

TEST(SlurmScript, EachTaskRendersItsChunkWithResumeIntoTheOutputFolder) {
    const Scratch scratch("tasks");
    FarmJob job = sampleJob(scratch.dir);
    // One line per call; the arguments as received (a quoted pattern stays one argument: the
    // line shows it with its space, and $# counts it once).
    writeExecutable(
        job.dustdome,
        "#!/bin/bash\necho \"$* cache=$DUSTDOME_CACHE_DIR lp=$LP_NUM_THREADS\" >> \"$CALLS\"\n"
        "[[ $# == 7 || $# == 11 ]] || echo \"unexpected argument count $#\" >> \"$CALLS\"\n");
    job.frames = FrameSet::range(5, 14);  // 10 frames, chunks of 4: 5-8, 9-12, 13-14
    const std::string show = job.show.string(), out = job.outputDir.string(),
                      tail = " cache=" + job.cacheDir.string() + " lp=2\n";
    EXPECT_EQ(runAllTasks(job, scratch.dir),
              "task 0\nrender " + show + " --frames 5-8 --resume --out " + out + tail +
                  "task 1\nrender " + show + " --frames 9-12 --resume --out " + out + tail +
                  "task 2\nrender " + show + " --frames 13-14 --resume --out " + out + tail);

    // A frame list (--missing-only): chunks span gaps, one render per chunk with a --frames
    // list; more render options are passed on, quoted.
    job.frames = FrameSet::of({2, 5, 6, 7, 8, 9, 20});
    job.renderOptions = {"--quality", "draft", "--pattern", "{show} {frame}.{ext}"};
    const std::string opts = " --quality draft --pattern {show} {frame}.{ext}";
    EXPECT_EQ(runAllTasks(job, scratch.dir),
              "task 0\nrender " + show + " --frames 2,5-7 --resume --out " + out + opts + tail +
                  "task 1\nrender " + show + " --frames 8-9,20 --resume --out " + out + opts +
                  tail);
}

TEST(SlurmScript, ATaskFailsWhenItsRenderFails) {
    const Scratch scratch("fail");
    FarmJob job = sampleJob(scratch.dir);
    writeExecutable(job.dustdome, "#!/bin/bash\nexit 3\n");
    const fs::path script = scratch.dir / "job.sbatch";
    writeFileAtomically(script, slurmBatchScript(job));
    const std::string cmd =
        "SLURM_ARRAY_TASK_ID=0 bash " + shellQuote(script.string()) + " > /dev/null";
    const int status = std::system(cmd.c_str());
    ASSERT_TRUE(WIFEXITED(status));
    EXPECT_EQ(WEXITSTATUS(status), 3);
    // A task id beyond the array is an error, not an empty success.
    const std::string beyond =
        "SLURM_ARRAY_TASK_ID=7 bash " + shellQuote(script.string()) + " 2> /dev/null";
    EXPECT_NE(std::system(beyond.c_str()), 0);
}

TEST(Sbatch, ParsesTheJobIdOfEveryOutputForm) {
    EXPECT_EQ(parseSbatchJobId("123\n"), "123");
    EXPECT_EQ(parseSbatchJobId("4567;cluster1\n"), "4567");
    EXPECT_EQ(parseSbatchJobId("Submitted batch job 89\n"), "89");
    EXPECT_EQ(parseSbatchJobId("sbatch: warning: x\n42\n"), "42");
    EXPECT_EQ(errorOf([] { parseSbatchJobId("sbatch: error: invalid partition\n"); }),
              "sbatch printed no job id: 'sbatch: error: invalid partition'");
}

TEST(Sbatch, SubmitsThroughTheGivenSbatchAndReportsItsErrors) {
    const Scratch scratch("sbatch");
    const fs::path fake = scratch.dir / "sbatch";
    writeExecutable(fake,
                    "#!/bin/bash\n[[ $1 == --parsable && -f $2 ]] || exit 9\necho '77;test'\n");
    const fs::path script = scratch.dir / "job.sbatch";
    writeFileAtomically(script, "#!/bin/bash\n");
    EXPECT_EQ(submitBatchScript(script, fake.string()), "77");
    const fs::path failing = scratch.dir / "sbatch-fails";
    writeExecutable(failing,
                    "#!/bin/bash\necho 'sbatch: error: Batch job submission failed: "
                    "Invalid partition name specified' >&2\nexit 1\n");
    EXPECT_EQ(
        errorOf([&] { submitBatchScript(script, failing.string()); }),
        "sbatch failed (exit 1) for '" + script.string() +
            "': sbatch: error: Batch job submission failed: Invalid partition name specified");
    EXPECT_EQ(errorOf([&] { submitBatchScript(script, (scratch.dir / "none").string()); }),
              "cannot run '" + (scratch.dir / "none").string() + "': No such file or directory");
}

TEST(Resources, FollowTheDocumentedFormula) {
    scene::SceneState state;  // 1024² dome, 128³ generated dust in a cube, preview quality
    state.stars.resize(1);
    const ResourceEstimate e = estimateResources(state, 10);
    // volumes 2*4*128³*(1+1)*8/7 B = 36.6 MiB, cube 6*652²*16*2*4/3 B = 103.8 MiB (face 652
    // for a 1024 fisheye), dome 3*1024²*16 B = 48 MiB, + 256: 444.4 MiB * 1.5 = 667 -> 768 MiB.
    EXPECT_EQ(e.memoryMiB, 768u);
    // 10 min + 3 * 10 frames * 12 s = 16 min -> 20.
    EXPECT_EQ(e.timeMinutes, 20);
    EXPECT_EQ(e.cpus, 4);
    // A 4K dome and a 512³ grid with four stars need more memory and time.
    state.dome.size = 4096;
    state.nebula.dust.generator.resolution = 512;
    state.stars.resize(4);
    const ResourceEstimate big = estimateResources(state, 10);
    // volumes 2*4*512³*5*8/7 B = 5851.4 MiB, cube 6*2608²*16*2*4/3 B = 1660.6 MiB, dome
    // 768 MiB: 1.5 * (8280 + 256) = 12804 -> 13056 MiB.
    EXPECT_EQ(big.memoryMiB, 13056u);
    // per frame 12 * 16 * 4 * 2.5 = 1920 s: 10 + 3 * 10 * 1920 / 60 = 970 min.
    EXPECT_EQ(big.timeMinutes, 970);
    EXPECT_EQ(slurmTime(big.timeMinutes), "16:10:00");
    EXPECT_EQ(slurmTime(15), "15");
    EXPECT_EQ(slurmTime(1500), "1-01:00:00");
}

}  // namespace
}  // namespace dustdome::farm
