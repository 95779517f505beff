// What `dustdome farm submit` decides before it writes a script: frames, folders, the cache,
// resource defaults and overrides, the render options passed on; and --mem values.
#include "dustdome/farm/farm.h"
#include "dustdome/timeline/show.h"

#include "dustdome/testing/error_of.h"

#include <gtest/gtest.h>

#include <unistd.h>

#include <cstdlib>
#include <filesystem>

namespace dustdome::farm {
namespace {

namespace fs = std::filesystem;
using testing::errorOf;

const fs::path k_show = fs::path(DUSTDOME_SOURCE_DIR) / "farm/tests/data/tiny.yaml";

SubmitOptions baseOptions(const fs::path& out) {
    SubmitOptions o;
    o.chunk = 4;
    o.render.output.directory = out;
    o.dustdome = "/opt/dustdome/bin/dustdome";
    o.cacheDir = "/shared/cache";
    return o;
}

TEST(FarmPlan, ChunksTheShowAndDerivesResourcesFromIt) {
    const timeline::Show show = timeline::Show::load(k_show);
    const FarmPlan plan = planFarmJob(show, k_show, baseOptions("/shared/renders/tiny"));
    const FarmJob& job = plan.job;
    EXPECT_EQ(job.frames.str(), "0-5");
    ASSERT_EQ(job.chunks().size(), 2u);  // 0-3, 4-5
    EXPECT_EQ(job.chunks()[1].str(), "4-5");
    EXPECT_EQ(job.outputDir, fs::path("/shared/renders/tiny"));
    EXPECT_EQ(job.logDir, fs::path("/shared/renders/tiny/farm/logs"));
    EXPECT_EQ(job.cacheDir, fs::path("/shared/cache"));
    EXPECT_EQ(job.show, k_show.lexically_normal());
    EXPECT_EQ(job.showName, "tiny");
    // tiny.yaml: 128² dome (face 82), 32³ grid, one star, draft: volumes 0.57 MiB, cube 1.6 MiB,
    // dome 0.75 MiB; 1.5 * (2.9 + 256) = 388 -> 512 MiB; 10 min + 3 * 4 * 6/64 s, rounded up
    // to 5 minutes -> 15.
    EXPECT_EQ(job.request.memoryMiB, 512u);
    EXPECT_EQ(job.request.time, "15");
    EXPECT_EQ(job.request.cpus, 4);
    EXPECT_TRUE(job.renderOptions.empty());
    EXPECT_NE(job.note.find("memory = 1.5 x (volumes"), std::string::npos);
}

TEST(FarmPlan, OptionsOverrideTheDefaultsAndAreForwardedToRender) {
    const timeline::Show show = timeline::Show::load(k_show);
    SubmitOptions o = baseOptions("/shared/renders/tiny");
    o.frames = "2-5";
    o.cpus = 2;
    o.memory = "3G";
    o.time = "1:30:00";
    o.gpus = 1;
    o.throttle = 3;
    o.partition = "gpu";
    o.render.output.quality = scene::QualityPreset::Final;
    o.render.output.size = 256;
    o.render.output.png = true;
    o.render.cpu = true;
    const FarmJob job = planFarmJob(show, k_show, o).job;
    EXPECT_EQ(job.frames.str(), "2-5");
    EXPECT_EQ(job.request.cpus, 2);
    EXPECT_EQ(job.request.memoryMiB, 3072u);
    EXPECT_EQ(job.request.time, "1:30:00");
    EXPECT_EQ(job.request.gpus, 1);
    EXPECT_EQ(job.request.throttle, 3);
    EXPECT_EQ(job.request.partition, "gpu");
    EXPECT_EQ(job.renderOptions,
              (std::vector<std::string>{"--quality", "final", "--size", "256", "--png", "--cpu"}));
}

TEST(FarmPlan, TheCacheIsTheEnvironmentsOrInTheOutputFolder) {
    const timeline::Show show = timeline::Show::load(k_show);
    SubmitOptions o = baseOptions("/shared/renders/tiny");
    o.cacheDir.clear();
    const char* saved = std::getenv("DUSTDOME_CACHE_DIR");
    const std::string savedValue = saved ? saved : "";
    ::setenv("DUSTDOME_CACHE_DIR", "/nfs/dustdome-cache", 1);
    EXPECT_EQ(planFarmJob(show, k_show, o).job.cacheDir, fs::path("/nfs/dustdome-cache"));
    ::unsetenv("DUSTDOME_CACHE_DIR");
    EXPECT_EQ(planFarmJob(show, k_show, o).job.cacheDir,
              fs::path("/shared/renders/tiny/farm/cache"));
    if (saved) ::setenv("DUSTDOME_CACHE_DIR", savedValue.c_str(), 1);
}

TEST(FarmPlan, MissingOnlyOnAnEmptyFolderTakesEveryFrameAsked) {
    const timeline::Show show = timeline::Show::load(k_show);
    const fs::path empty = fs::path(DUSTDOME_BINARY_DIR) / "test-scratch" / "farm" /
                           ("empty-" + std::to_string(::getpid()));
    SubmitOptions o = baseOptions(empty);
    o.missingOnly = true;
    o.frames = "1-3,5";
    const FarmPlan plan = planFarmJob(show, k_show, o);
    ASSERT_TRUE(plan.status);
    EXPECT_EQ(plan.status->missing.str(), "1-3,5");
    EXPECT_TRUE(plan.status->complete.empty());
    EXPECT_EQ(plan.job.frames.str(), "1-3,5");
    EXPECT_FALSE(fs::exists(empty));  // planning writes nothing
}

TEST(FarmPlan, RejectsBadChunksFramesAndMemory) {
    const timeline::Show show = timeline::Show::load(k_show);
    SubmitOptions o = baseOptions("/shared/renders/tiny");
    o.chunk = 0;
    EXPECT_EQ(errorOf([&] { planFarmJob(show, k_show, o); }),
              "--chunk must be at least 1 frame per task (got 0)");
    o = baseOptions("/shared/renders/tiny");
    o.frames = "4-9";
    EXPECT_EQ(errorOf([&] { planFarmJob(show, k_show, o); }),
              "--frames 4-9 reaches outside the show's frames 0-5");
    o = baseOptions("/shared/renders/tiny");
    o.memory = "lots";
    EXPECT_EQ(errorOf([&] { planFarmJob(show, k_show, o); }),
              "--mem 'lots' is not a memory size (expected MiB such as 4096, or 4096M, 8G, 1T)");
}

TEST(FarmPlan, MemorySizesAreReadAsSbatchReadsThem) {
    EXPECT_EQ(parseMemoryMiB("4096"), 4096u);
    EXPECT_EQ(parseMemoryMiB("512M"), 512u);
    EXPECT_EQ(parseMemoryMiB("8g"), 8192u);
    EXPECT_EQ(parseMemoryMiB("1T"), 1048576u);
    EXPECT_THROW(parseMemoryMiB("0"), Error);
    EXPECT_THROW(parseMemoryMiB("G"), Error);
    EXPECT_THROW(parseMemoryMiB("1.5G"), Error);
    EXPECT_THROW(parseMemoryMiB(""), Error);
}

}  // namespace
}  // namespace dustdome::farm
