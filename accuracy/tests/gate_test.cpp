// The accuracy gate (issue 17 item 6, accuracy/include/dustdome/accuracy/gate.h): its bound, its
// baseline file, and that it fails when the fast renderer is made wrong (docs/accuracy.md "The
// gate"). The perturbation runs are at the CI gate's own sizes (AccuracySizes::quick) and share
// one set of references, so what they show is what `accuracy_gate` can catch.
#include "dustdome/accuracy/gate.h"
#include "dustdome/testing/error_of.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>

using namespace dustdome;
using namespace dustdome::accuracy;

TEST(AccuracyGate, NormalQuantile) {
    // Values of the inverse normal CDF (Python's statistics.NormalDist().inv_cdf(1 − p)).
    EXPECT_NEAR(normalQuantileAbove(0.025), 1.9599639845400536, 1e-9);
    EXPECT_NEAR(normalQuantileAbove(1e-3), 3.090232306167813, 1e-9);
    EXPECT_NEAR(normalQuantileAbove(0.01 / 336), 4.014690664898838, 1e-9);
    EXPECT_NEAR(normalQuantileAbove(0.5), 0.0, 1e-12);
    EXPECT_EQ(dustdome::testing::errorOf([] { normalQuantileAbove(0.0); }),
              "normalQuantileAbove: p must be in (0, 1) (got 0)");
}

namespace {

// A hand-made run: two scenes × two configurations with given V errors and sds.
AccuracyMeasurements syntheticRun(double v00, double sd00) {
    AccuracyMeasurements run;
    run.sizes = AccuracySizes::quick();
    run.seed = 7;
    run.date = "2026-12-17 00:00 UTC";
    run.scenes = {"a", "b"};
    run.configs = {"draft", "final"};
    run.results.assign(2, std::vector<AccuracyMeasurement>(2));
    for (std::size_t s = 0; s < 2; ++s)
        for (std::size_t c = 0; c < 2; ++c) {
            ImageError& e = run.results[s][c].error;
            for (int k = 0; k < 3; ++k) {
                e.channel[k] = 0.1 + 0.01 * double(s + 2 * c + k);
                e.channelSd[k] = 0.01;
                e.noise[k] = 0.05;
            }
            e.display = 0.05;
            e.displaySd = 0.001;
            run.results[s][c].levels = int(c);
        }
    run.results[0][0].error.channel[1] = v00;
    run.results[0][0].error.channelSd[1] = sd00;
    return run;
}

}  // namespace

TEST(AccuracyGate, BoundIsKTimesTheCombinedSd) {
    // 2 scenes × 2 configurations × 4 errors = 16 comparisons: k = z(0.01/16) = 3.2272.
    const AccuracyMeasurements base = syntheticRun(0.20, 0.01);
    const double k = normalQuantileAbove(0.01 / 16);
    const double bound = k * std::hypot(0.01, 0.02);
    // Just inside and just outside the bound, with the run's own sd 0.02.
    const GateResult inside = checkAgainstBaseline(syntheticRun(0.20 + 0.999 * bound, 0.02), base);
    EXPECT_TRUE(inside.passed()) << inside.summary();
    EXPECT_NEAR(inside.k, k, 1e-12);
    EXPECT_EQ(inside.rows.size(), 16u);
    const GateResult outside = checkAgainstBaseline(syntheticRun(0.20 + 1.001 * bound, 0.02), base);
    EXPECT_FALSE(outside.passed());
    ASSERT_EQ(outside.regressions(), 1);
    for (const GateRow& r : outside.rows)
        if (r.verdict == GateVerdict::Regression) {
            EXPECT_EQ(r.scene, "a");
            EXPECT_EQ(r.config, "draft");
            EXPECT_EQ(r.metric, "V");
            EXPECT_NEAR(r.bound, bound, 1e-12);
            EXPECT_NEAR(r.z(), 1.001 * k, 1e-9);
        }
    // A decrease beyond the bound is an improvement: reported, not a failure.
    const GateResult better = checkAgainstBaseline(syntheticRun(0.20 - 1.001 * bound, 0.02), base);
    EXPECT_TRUE(better.passed());
    EXPECT_EQ(better.improvements(), 1);
}

TEST(AccuracyGate, EveryRowMustBeCompared) {
    const AccuracyMeasurements base = syntheticRun(0.2, 0.01);
    AccuracyMeasurements fewer = base;
    fewer.configs.pop_back();
    for (auto& row : fewer.results) row.pop_back();
    const GateResult g = checkAgainstBaseline(fewer, base);
    EXPECT_FALSE(g.passed());
    EXPECT_EQ(g.unmatched,
              (std::vector<std::string>{"a, final: in the baseline, not in this run",
                                        "b, final: in the baseline, not in this run"}));
    const GateResult h = checkAgainstBaseline(base, fewer);
    EXPECT_FALSE(h.passed());
    EXPECT_EQ(h.unmatched.size(), 2u);
    // Other fast images (the small sizes' grid, image and table) cannot be compared...
    AccuracyMeasurements small = base;
    small.sizes = AccuracySizes::small();
    EXPECT_EQ(dustdome::testing::errorOf([&] { checkAgainstBaseline(small, base); }),
              "accuracy gate: the baseline was measured at " + AccuracySizes::quick().describe() +
                  ", this run at " + AccuracySizes::small().describe() +
                  "; compare a run with a baseline of the same grid, image and table sizes");
    // ... while other reference paths can (the full sizes' fast images are the quick ones'): the
    // rows' sds hold the reference's noise.
    AccuracyMeasurements full = base;
    full.sizes = AccuracySizes::full();
    EXPECT_TRUE(checkAgainstBaseline(full, base).passed());
}

// `accuracy report --scenes REGEX`: the scenes by a regular expression on their names, in the
// full list's order (their indices give their reference seeds); bad expressions are named.
TEST(AccuracyScenes, SelectedByRegularExpression) {
    const std::vector<AccuracySceneSpec> all = accuracyScenes();
    EXPECT_EQ(selectedScenes("").size(), all.size());
    const std::vector<std::size_t> outside = selectedScenes("tau 10 .*outside|g 0.95");
    ASSERT_EQ(outside.size(), 3u);
    EXPECT_EQ(all[outside[0]].name(), "tau 10 smooth outside");
    EXPECT_EQ(all[outside[1]].name(), "tau 10 clumpy outside");
    EXPECT_EQ(all[outside[2]].name(), "sphere tau 0.1 g 0.95");
    EXPECT_TRUE(std::is_sorted(outside.begin(), outside.end()));
    EXPECT_EQ(dustdome::testing::errorOf([] { selectedScenes("tau (1"); }).rfind("accuracy: --scenes 'tau (1' is not a regular expression: ", 0),
              0u);
    EXPECT_EQ(dustdome::testing::errorOf([] { selectedScenes("nebula"); }).rfind("accuracy: --scenes 'nebula' matches no scene (the scenes: tau 0.1 smooth outside, ", 0),
              0u);
}

TEST(AccuracyGate, BaselineFileRoundTrips) {
    const AccuracyMeasurements run = syntheticRun(0.123456789012345678, 0.0123456789);
    const AccuracyMeasurements back = parseBaseline(baselineJson(run), "test.json");
    EXPECT_TRUE(back.sizes == run.sizes);
    EXPECT_EQ(back.seed, run.seed);
    EXPECT_EQ(back.date, run.date);
    EXPECT_EQ(back.scenes, run.scenes);
    EXPECT_EQ(back.configs, run.configs);
    for (std::size_t s = 0; s < 2; ++s)
        for (std::size_t c = 0; c < 2; ++c) {
            const ImageError &a = run.results[s][c].error, &b = back.results[s][c].error;
            for (int k = 0; k < 3; ++k) {
                EXPECT_EQ(a.channel[k], b.channel[k]);
                EXPECT_EQ(a.channelSd[k], b.channelSd[k]);
                EXPECT_EQ(a.noise[k], b.noise[k]);
            }
            EXPECT_EQ(a.display, b.display);
            EXPECT_EQ(a.displaySd, b.displaySd);
            EXPECT_EQ(run.results[s][c].levels, back.results[s][c].levels);
        }
    EXPECT_TRUE(checkAgainstBaseline(back, run).passed());
    EXPECT_EQ(dustdome::testing::errorOf(
                  [] { parseBaseline("{\"format\": \"something else\"}", "x.json"); }),
              "x.json: not a baseline of format \"dustdome accuracy baseline 1\"");
    EXPECT_EQ(dustdome::testing::errorOf([] { readBaseline("/nonexistent/baseline.json"); }),
              "cannot read '/nonexistent/baseline.json': No such file or directory");
}

TEST(AccuracyGate, FailsOnAFaultyRendererButNotOnAnUnchangedOne) {
    MeasureCache cache;
    MeasureOptions o;
    // Small sizes, so that this runs in seconds. The CI gate's own sizes are checked by the report
    // itself: every run applies gateFaults() to its fast images, and `accuracy_gate` fails when one
    // of them passes. Here the reference is 4 times noisier, so the faults are twice as large.
    o.sizes = AccuracySizes::small();
    o.cache = &cache;
    const AccuracyMeasurements baseline = measureAccuracy(o);
    {
        SCOPED_TRACE("unchanged, the same seed");
        const GateResult g = checkAgainstBaseline(measureAccuracy(o), baseline);
        EXPECT_TRUE(g.passed()) << g.summary();
        for (const GateRow& r : g.rows)
            ASSERT_EQ(r.now, r.baseline) << r.scene << ", " << r.config << ", " << r.metric;
        // The bound is never zero: every row has light and so reference noise.
        for (const GateRow& r : g.rows)
            ASSERT_GT(r.bound, 0.0) << r.scene << ", " << r.config << ", " << r.metric;
    }
    {
        SCOPED_TRACE("unchanged, another seed");
        // A redrawn reference: every error moves, within the bound (a false alarm has probability
        // at most 1% by construction; these seeds are fixed, so the outcome is too).
        MeasureCache other{cache.table, {}};
        MeasureOptions p = o;
        p.seed = 2;
        p.cache = &other;
        const GateResult g = checkAgainstBaseline(measureAccuracy(p), baseline);
        EXPECT_TRUE(g.passed()) << g.summary();
        int moved = 0;
        for (const GateRow& r : g.rows) moved += r.now != r.baseline ? 1 : 0;
        EXPECT_GT(moved, int(g.rows.size()) * 9 / 10);
    }
    for (const RendererFault& fault : gateFaults(2.0)) {
        SCOPED_TRACE(fault.name);
        MeasureOptions p = o;
        p.perturbFast = fault.apply;
        const AccuracyMeasurements run = measureAccuracy(p);
        const GateResult g = checkAgainstBaseline(run, baseline);
        EXPECT_FALSE(g.passed()) << g.summary();
        // The fault reached the fast renderer only: the reference noise is the baseline's.
        for (std::size_t si = 0; si < run.scenes.size(); ++si)
            ASSERT_EQ(run.results[si][0].error.noise[1], baseline.results[si][0].error.noise[1]);
    }
}
