// Non-finite texels in the cube must not make non-finite domemaster pixels (the bug this fixes:
// one NaN texel from the renderer turned every pixel whose samples touched it into NaN, which
// an EXR frame then carries to the dome).
#include "dustdome/fisheye/resample.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>

using namespace dustdome;
using namespace dustdome::fisheye;

TEST(ResampleNonFinite, NanAndInfTexelsContributeBlack) {
    const int w = 16;
    CubeMap cube(w, {"R", "G", "B"});
    for (auto& face : cube.faces)
        for (float& v : face.pixels) v = 0.5f;
    // The zenith is at the centre of +y, between texels 7 and 8: poison texel (7, 7) there.
    image::Image& top = cube.face(CubeFace::PosY);
    top.at(7, 7, 0) = std::numeric_limits<float>::quiet_NaN();
    top.at(7, 7, 1) = std::numeric_limits<float>::infinity();
    top.at(7, 7, 2) = -std::numeric_limits<float>::infinity();
    const DomemasterSpec spec{.size = 32};
    const image::Image img = resampleToDomemaster(cube, spec, {.supersample = 2});
    int touched = 0;
    for (int y = 0; y < spec.size; ++y)
        for (int x = 0; x < spec.size; ++x) {
            for (std::size_t c = 0; c < 4; ++c)
                ASSERT_TRUE(std::isfinite(img.at(x, y, c))) << x << "," << y;
            const float a = img.at(x, y, 3);
            // Each channel is 0.5·alpha minus what the dropped samples would have given; every
            // channel of the poisoned texel is non-finite, so all three agree.
            EXPECT_LE(img.at(x, y, 0), 0.5f * a + 1e-6f);
            EXPECT_EQ(img.at(x, y, 0), img.at(x, y, 1));
            EXPECT_EQ(img.at(x, y, 0), img.at(x, y, 2));
            if (img.at(x, y, 0) < 0.5f * a - 1e-6f) ++touched;
        }
    // The four pixels around the centre sample within a texel of the zenith (a 16-texel face
    // spans 90°, a pixel of the 32-pixel master 5.6°), and their samples there are dropped.
    EXPECT_GE(touched, 4);
    EXPECT_FLOAT_EQ(img.at(0, 16, 0), 0.5f * img.at(0, 16, 3))
        << "far from the bad texel: untouched";
}
