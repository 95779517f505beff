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
    EXPECT_GE(stats.photons, 3 * p.photons);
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
