// The catalog's file and converter, and the sky's brightness, colour and orientation (issue 23
// item 7; docs/sky.md). Dome positions and extinction are tested with the renderer
// (core/render/tests/sky_image_test.cpp).
#include "dustdome/sky/sky.h"
#include "dustdome/base/error.h"
#include "dustdome/optics/star_color.h"
#include "dustdome/sky/catalog.h"
#include "dustdome/testing/error_of.h"

#include <gtest/gtest.h>

#include <glm/geometric.hpp>
#include <glm/matrix.hpp>

#include <cmath>
#include <cstring>
#include <numbers>
#include <sstream>

namespace dustdome::sky {
namespace {

constexpr double k_rad = std::numbers::pi / 180.0;

// Three lines of kstars-data's stars.dat as shipped (Sirius, Rigel, a star without B−V made from
// Betelgeuse's line) and a comment.
const char* k_kstarsLines =
    "# RA DEC pmRA pmDEC plx mag BV SpT\n"
    "064508.92 -164258.0 -000546.0-001223.100379.2 -1.4400.01A0 1            , alp CMa, Sirius\n"
    "051432.27 -081205.9 +000001.9-000000.600004.2 00.18-0.03B8 0 0.05   2.07, bet Ori, Rigel\n"
    "055510.31 +072425.4 +000027.3+000010.900007.6 07.45     M2 0\n";

TEST(SkyCatalog, ParsesKStarsColumns) {
    std::istringstream in(k_kstarsLines);
    const StarCatalog c = parseKStarsCatalog(in, "stars.dat", 8.0);
    ASSERT_EQ(c.stars.size(), 3u);
    // Sirius: 06h45m08.92s = 101.28717 deg, -16 42 58.0 = -16.71611 deg (float precision).
    EXPECT_NEAR(double(c.stars[0].raRad) / k_rad, 101.2871667, 1e-4);
    EXPECT_NEAR(double(c.stars[0].decRad) / k_rad, -16.7161111, 1e-4);
    EXPECT_FLOAT_EQ(c.stars[0].vMag, -1.44f);
    EXPECT_FLOAT_EQ(c.stars[0].bMinusV, 0.01f);
    EXPECT_FLOAT_EQ(c.stars[1].bMinusV, -0.03f);
    EXPECT_TRUE(std::isnan(c.stars[2].bMinusV));
    std::istringstream again(k_kstarsLines);
    EXPECT_EQ(parseKStarsCatalog(again, "stars.dat", 6.5).stars.size(), 2u);  // the limit
}

TEST(SkyCatalog, BadLineNamesLineAndColumn) {
    std::istringstream in("# c\n064508.92 -164258.0 -000546.0-001223.100379.2 -1.x400.01A0 1\n");
    EXPECT_EQ(testing::errorOf([&] { parseKStarsCatalog(in, "stars.dat", 8.0); }),
              "stars.dat:2:47: error: V magnitude '-1.x4' is not a number");
    std::istringstream sign("064508.92 *164258.0 -000546.0-001223.100379.2 -1.4400.01A0 1\n");
    EXPECT_EQ(testing::errorOf([&] { parseKStarsCatalog(sign, "stars.dat", 8.0); }),
              "stars.dat:1:11: error: declination sign '*' is not + or -");
}

TEST(SkyCatalog, FileRoundTripAndSizeChecks) {
    StarCatalog c;
    c.magnitudeLimit = 8.0f;
    c.stars = {{1.0f, -0.5f, 2.0f, 0.3f}, {2.0f, 0.25f, 7.5f, std::nanf("")}};
    const std::vector<std::byte> b = c.toBytes();
    ASSERT_EQ(b.size(), k_catalogHeaderBytes + 2 * k_catalogRecordBytes);
    const StarCatalog r = StarCatalog::fromBytes(b, "t.ddstars");
    ASSERT_EQ(r.stars.size(), 2u);
    EXPECT_EQ(r.magnitudeLimit, 8.0f);
    EXPECT_EQ(r.stars[1].raRad, 2.0f);
    EXPECT_TRUE(std::isnan(r.stars[1].bMinusV));

    std::vector<std::byte> cut(b.begin(), b.end() - 1);
    EXPECT_EQ(testing::errorOf([&] { StarCatalog::fromBytes(cut, "t.ddstars"); }),
              "t.ddstars: the header says 2 stars (64 bytes), the file has 63 bytes");
    std::vector<std::byte> huge = b;
    const std::uint64_t n = std::uint64_t(1) << 40;  // refused before any allocation
    std::memcpy(huge.data() + 16, &n, sizeof n);
    EXPECT_EQ(testing::errorOf([&] { StarCatalog::fromBytes(huge, "t.ddstars"); }),
              "t.ddstars: the header says 1099511627776 stars, more than the 5000000 read");
    std::vector<std::byte> other = b;
    other[0] = std::byte{'X'};
    EXPECT_EQ(testing::errorOf([&] { StarCatalog::fromBytes(other, "t.ddstars"); }),
              "t.ddstars: not a dustdome star catalog (no DDSTARS header; make one with `dustdome "
              "sky convert`)");
}

TEST(SkyCatalog, BuiltinIsCompleteToMagnitude6_5) {
    const StarCatalog& c = StarCatalog::builtin();
    // kstars-data 3.6.2's stars.dat has 8874 stars to V = 6.5 (docs/sky.md).
    EXPECT_EQ(c.stars.size(), 8874u);
    EXPECT_FLOAT_EQ(c.magnitudeLimit, 6.5f);
    EXPECT_FLOAT_EQ(c.stars.front().vMag, -1.44f);  // Sirius, brightest first
    for (std::size_t i = 1; i < c.stars.size(); ++i)
        ASSERT_LE(c.stars[i - 1].vMag, c.stars[i].vMag);
}

TEST(SkyFlux, FiveMagnitudesAreAHundredfold) {
    // Pogson's ratio, exact in the formula up to rounding.
    for (double v : {-1.44, 0.0, 3.0, 6.5})
        EXPECT_NEAR(fluxFromMagnitude(v) / fluxFromMagnitude(v + 5.0), 100.0, 1e-10);
    EXPECT_NEAR(fluxFromMagnitude(1.0) / fluxFromMagnitude(2.0), std::pow(10.0, 0.4), 1e-12);
    // The zero point: the Sun at 10 pc (M_V = 4.83) is the show's 1 L_sun star at 10 pc.
    EXPECT_NEAR(fluxFromMagnitude(k_sunAbsoluteV), 1.0 / (4.0 * std::numbers::pi * 100.0), 1e-15);
}

TEST(SkyColour, OrderedByBMinusV) {
    // Ballesteros (2012) gives the Sun's B−V = 0.65 about its 5772 K (the paper's check: 5778 K).
    EXPECT_NEAR(temperatureFromBMinusV(0.65), 5772.0, 0.01 * 5772.0);
    EXPECT_DOUBLE_EQ(temperatureFromBMinusV(std::nan("")), optics::k_whiteTemperatureK);
    // Bluer stars (smaller B−V) are hotter and have a larger B/R ratio, strictly.
    double lastT = 1e30, lastBR = 1e30;
    for (double bv = -0.4; bv <= 2.5; bv += 0.1) {
        const double t = temperatureFromBMinusV(bv);
        const optics::Rgb c = optics::starColor(t);
        EXPECT_LT(t, lastT) << bv;
        EXPECT_LT(c.b / c.r, lastBR) << bv;
        EXPECT_DOUBLE_EQ(c.g, 1.0);  // the V channel carries the flux
        lastT = t;
        lastBR = c.b / c.r;
    }
}

TEST(SkyOrientation, NebulaDirectionAlongMinusZNorthUp) {
    const double ra = 84.104 * k_rad, dec = -6.716 * k_rad;  // NGC 1999
    const glm::dmat3 m = skyToWorld(ra, dec);
    const glm::dvec3 front = m * equatorialDirection(ra, dec);
    EXPECT_NEAR(front.z, -1.0, 1e-12);
    const glm::dvec3 north = m * equatorialDirection(ra, dec + 1e-3);
    EXPECT_GT(north.y, 0.0);
    EXPECT_NEAR(north.x, 0.0, 1e-12);
    const glm::dvec3 east = m * equatorialDirection(ra + 1e-3, dec);
    EXPECT_LT(east.x, 0.0);  // east to the left, seen from inside
    EXPECT_NEAR(glm::determinant(m), 1.0, 1e-12);
}

}  // namespace
}  // namespace dustdome::sky
