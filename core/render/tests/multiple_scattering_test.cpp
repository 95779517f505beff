// The object-space multiple scattering's solution (multiple_scattering.h): deterministic whatever
// the thread count, and its parameters validated. Its accuracy is measured on the uniform sphere
// against an exact Monte-Carlo (accuracy/tests/sphere_test.cpp); its GPU/CPU use in
// gpu_renderer_test.cpp.
#include "dustdome/render/multiple_scattering.h"

#include "dustdome/testing/error_of.h"
#include "test_scenes.h"

#include <gtest/gtest.h>

#include <glm/geometric.hpp>

#include <tbb/global_control.h>
#include <tbb/task_arena.h>

#include <cmath>
#include <cstdio>
#include <cstring>

using namespace dustdome;
using namespace dustdome::render;
using namespace dustdome::render::testing;

TEST(MultipleScattering, IsTheSameWhateverTheThreadCount) {
    // Blocks have their own streams and the tallies are integer sums: bit for bit the same.
    const volumes::Box box{{-1, -1, -1}, {2, 2, 2}};
    auto t = makeScene(box, {24, 24, 24}, [](glm::dvec3 p) { return glm::length(p) < 0.8 ? 3.0 : 0.2; },
                       {{{0.1, 0, 0}, {1, 0.8, 0.5}}, {{-0.5, 0.2, 0.3}, {0.2, 0.3, 0.6}}}, 0.6, 0.6);
    MultipleScatteringParams p;
    p.photons = 20000;
    const optics::HenyeyGreenstein hg(0.6);
    MultipleScatteringStats stats;
    const MultipleScattering many = computeMultipleScattering(t->scene, hg, p, &stats);
    MultipleScattering one;
    {
        tbb::task_arena arena(1);
        arena.execute([&] { one = computeMultipleScattering(t->scene, hg, p); });
    }
    EXPECT_GE(stats.photons, p.photons);
    EXPECT_GT(stats.interactions, stats.photons / 2);
    for (std::size_t c = 0; c < 3; ++c) {
        const auto& a = many.moments[c].values();
        const auto& b = one.moments[c].values();
        ASSERT_EQ(a.size(), b.size());
        EXPECT_EQ(std::memcmp(a.data(), b.data(), a.size() * sizeof(a[0])), 0) << "channel " << c;
        float peak = 0;
        for (const glm::vec4& v : a) peak = std::max(peak, v.w);
        EXPECT_GT(peak, 0.0f) << "light was tallied";
    }
    EXPECT_DOUBLE_EQ(many.g, 0.6);
}

TEST(MultipleScattering, RejectsBadParameters) {
    MultipleScatteringParams p;
    p.photons = 0;
    EXPECT_EQ(dustdome::testing::errorOf([&] { p.validate(); }), "multiple scattering: photons must be positive");
    p.photons = 10;
    p.maxGridEdge = 1;
    EXPECT_EQ(dustdome::testing::errorOf([&] { p.validate(); }),
              "multiple scattering: maxGridEdge 1 must be at least 2");
}

TEST(MultipleScattering, TheChannelsShareTheirPhotonsNoise) {
    // Issue 21 (a): the three channels are tallied along the same photon paths, so their noise
    // is correlated and the colour of the multiply scattered light is far less noisy than its
    // brightness. Two seeds' solutions compared cell by cell where the light is brighter than a
    // tenth of its peak: the RMS of the change in ln φ0 (V) and in ln(φ0_c / φ0_V) for R and B.
    // With independent walks per channel the colour's change is the difference of two
    // independent noises, about √2 times the brightness's (measured with them: 1.44 and 1.55
    // times); sharing the paths leaves only the spread of the channels' weights (measured: 0.18
    // and 0.20 times). Half is far from both.
    const volumes::Box box{{-1, -1, -1}, {2, 2, 2}};
    auto t = makeScene(box, {32, 32, 32}, [](glm::dvec3 p) { return glm::length(p) < 0.9 ? 2.0 : 0.0; },
                       {{{0.0, 0, 0}, {1, 1, 1}}}, 0.6, 0.6);
    const optics::HenyeyGreenstein hg(0.6);
    MultipleScatteringParams p;
    p.photons = 40000;
    p.maxGridEdge = 16;
    const MultipleScattering one = computeMultipleScattering(t->scene, hg, p);
    p.seed = 2;
    const MultipleScattering two = computeMultipleScattering(t->scene, hg, p);
    float peak = 0;
    for (const glm::vec4& v : one.moments[1].values()) peak = std::max(peak, v.w);
    double lum = 0, chroma[2] = {0, 0};
    int cells = 0;
    for (std::size_t i = 0; i < one.moments[1].values().size(); ++i) {
        auto at = [&](const MultipleScattering& m, std::size_t c) { return double(m.moments[c].values()[i].w); };
        if (at(one, 1) < 0.1 * double(peak) || at(two, 1) < 0.1 * double(peak)) continue;
        const double dV = std::log(at(one, 1) / at(two, 1));
        lum += dV * dV;
        for (std::size_t c : {0, 2}) {
            const double d = std::log(at(one, c) / at(two, c)) - dV;
            chroma[c == 0 ? 0 : 1] += d * d;
        }
        ++cells;
    }
    ASSERT_GT(cells, 100);
    const double lumRms = std::sqrt(lum / cells);
    std::printf("cells %d: brightness noise %.4f, colour noise R/V %.4f, B/V %.4f\n", cells, lumRms,
                std::sqrt(chroma[0] / cells), std::sqrt(chroma[1] / cells));
    EXPECT_GT(lumRms, 0.0) << "two seeds differ";
    for (double c : chroma) EXPECT_LT(std::sqrt(c / cells), 0.5 * lumRms);
}
