// The sky background (estimateBackground), the star's position (estimateCenter), and what the
// visible image constrains of the dust in the radio pipeline (docs/reconstruct.md, "Limits").
#include "dustdome/reconstruct/inputs.h"
#include "dustdome/reconstruct/outputs.h"
#include "dustdome/reconstruct/synthetic.h"

#include "dustdome/image/exr.h"
#include "dustdome/testing/error_of.h"

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <iostream>
#include <random>

namespace dustdome::reconstruct {
namespace {

using synthetic::syntheticPair;

TEST(Background, IsTheClippedMedianAndNoiseOfTheSky) {
    const double noise = 0.01, offset = 0.05;
    auto p = syntheticPair(32, 73.0, 20.0, true, noise, 5);
    for (double& v : p.visible.values) v += offset;
    const BackgroundEstimate b = estimateBackground(p.visible);
    // The corners outside the inscribed circle: 1024 (1 - π/4) ≈ 220 pixels, all sky (the
    // nebula ends at ρ ≈ 0.8 of the half side).
    EXPECT_NEAR(b.pixels, 1024 * (1.0 - M_PI / 4.0), 12.0);
    // Standard errors over N Gaussian pixels: the median 1.2533 σ/√N, the 1.4826 MAD
    // 1.1664 σ/√N (asymptotic variances π/2 and 1.3605); 4 of them.
    const double n = b.pixels;
    EXPECT_NEAR(b.level, offset, 4.0 * 1.2533 * noise / std::sqrt(n));
    EXPECT_NEAR(b.sigma, noise, 4.0 * 1.1664 * noise / std::sqrt(n));
    // A mask selects the sky instead: here the left column only (32 pixels, all sky).
    std::vector<double> mask(p.visible.values.size(), 0.0);
    for (int y = 0; y < 32; ++y) mask[std::size_t(y) * 32] = 1.0;
    const BackgroundEstimate m = estimateBackground(p.visible, &mask);
    EXPECT_EQ(m.pixels, 32);
    EXPECT_NEAR(m.level, offset, 4.0 * 1.2533 * noise / std::sqrt(32.0));
    // Noise-free sky: exactly zero.
    const auto clean = syntheticPair(32, 73.0, 20.0, true);
    EXPECT_EQ(estimateBackground(clean.visible).level, 0.0);
    EXPECT_EQ(estimateBackground(clean.visible).sigma, 0.0);
}

TEST(Center, IsTheCentroidOfTheEmissionImageOffCentre) {
    // The star off the grid's centre. The emission image of a nebula symmetric about its
    // equator is point-symmetric about the star, and pixel centres at integer offsets from it
    // keep that symmetry: on a 40x40 grid that holds the whole map (radius 16 px) around a star
    // at (23, 18), the centroid is the star up to the rays' midpoint march, whose last partial
    // step is not mirrored (measured 7e-9 px; 1e-6 allows for other compilers' rounding).
    Nebula gas;
    gas.gas = synthetic::truthNebula().gas;
    const ImageGeometry geo{.width = 40,
                            .height = 40,
                            .pixelSize = 2.0 / 32,
                            .centerX = 23.0,
                            .centerY = 18.0,
                            .inclinationDeg = 60.0,
                            .orientationDeg = 25.0};
    const ObservedImage whole{40, 40, renderImage(gas, geo, ModelTerms::EmissionOnly), {}};
    double cx = 0.0, cy = 0.0;
    estimateCenter(whole, estimateBackground(whole), cx, cy);
    EXPECT_NEAR(cx, 23.0, 1e-6);
    EXPECT_NEAR(cy, 18.0, 1e-6);
    // On a 32x32 grid with the star 3 px right and 2 px up of its centre, the frame cuts the
    // map's outer edge (ρ > 13/16, where the gas is below e^-4.7 of its peak): a 7e-4 px shift
    // (measured; 2e-3 px bounds it), far below the noise's standard error below.
    const auto p = syntheticPair(32, 60.0, 25.0, true, 0.0, 1, 3.0, -2.0);
    // With 1% noise: the centroid's standard error σ √(Σ (x - cx)²) / Σ v over the pixels used,
    // 4 of them (the 3σ cut keeps the same pixels on both sides to within the noise).
    const auto q = syntheticPair(32, 60.0, 25.0, true, 0.01, 7, 3.0, -2.0);
    const BackgroundEstimate b = estimateBackground(q.first);
    estimateCenter(q.first, b, cx, cy);
    double sx = 0.0, sy = 0.0, sv = 0.0;
    for (int y = 0; y < 32; ++y)
        for (int x = 0; x < 32; ++x) {
            const double v = q.first.values[std::size_t(y * 32 + x)] - b.level;
            if (v <= 3.0 * b.sigma) continue;
            sx += (x + 0.5 - cx) * (x + 0.5 - cx);
            sy += (y + 0.5 - cy) * (y + 0.5 - cy);
            sv += v;
        }
    std::cout << "[ centre ] noisy (" << cx << ", " << cy << ") truth (" << q.centerX << ", "
              << q.centerY << "), standard errors " << b.sigma * std::sqrt(sx) / sv << ", "
              << b.sigma * std::sqrt(sy) / sv << "\n";
    EXPECT_NEAR(cx, q.centerX, 4.0 * b.sigma * std::sqrt(sx) / sv);
    EXPECT_NEAR(cy, q.centerY, 4.0 * b.sigma * std::sqrt(sy) / sv);
    // The reconstruction at the estimated centre (angles given) fits both images to the target.
    ReconstructionSettings s;
    s.levels = 3;
    s.maxIterations = 60;
    s.inclinationDeg = 60.0;
    s.orientationDeg = 25.0;
    estimateCenter(p.first, estimateBackground(p.first), cx, cy);
    const Reconstruction r = reconstruct(p.first, p.visible, cx, cy, Pipeline::Radio, s);
    EXPECT_LT(r.first.rms, 0.015);
    EXPECT_LT(r.visible.rms, 0.015);
    EXPECT_LT(synthetic::mapError(r.nebula.gas, synthetic::truthGas), 0.1);
}

TEST(Background, IsSubtractedByTheAlignmentAndReported) {
    // EXR files of the pair with a sky level of 0.2 (of the nebula's peak) in the visible image
    // and 0.1 in the first, 1% noise, the star 2 px left of the centre.
    const double noise = 0.01;
    auto p = syntheticPair(32, 73.0, 20.0, true, noise, 11, -2.0, 0.0);
    const std::filesystem::path dir =
        std::filesystem::temp_directory_path() / "dustdome_reconstruct_background";
    std::filesystem::create_directories(dir);
    const auto write = [&](const ObservedImage& im, double sky, const std::filesystem::path& f) {
        image::Image img(im.width, im.height, {"Y"});
        for (std::size_t i = 0; i < im.values.size(); ++i)
            img.pixels[i] = float(im.values[i] + sky);
        image::ExrWriteOptions w;
        w.pixelType = image::ExrPixelType::Float;
        image::writeExr(f, img, w);
    };
    write(p.first, 0.1, dir / "first.exr");
    write(p.visible, 0.2, dir / "visible.exr");
    const AlignedPair a = alignImages(readSkyImage(dir / "first.exr"),
                                      readSkyImage(dir / "visible.exr"), {.size = 32});
    // The level in file units (the peak divided out), to 4 standard errors of the median over
    // the ~220 corner pixels (the peak itself carries the noise too: 1% of it).
    const double se = 4.0 * 1.2533 * noise / std::sqrt(220.0);
    EXPECT_NEAR(a.visibleBackground.level * a.visiblePeak, 0.2, se + 0.01 * 0.2);
    EXPECT_NEAR(a.firstBackground.level * a.firstPeak, 0.1, se + 0.01 * 0.1);
    EXPECT_NEAR(a.visibleBackground.sigma * a.visiblePeak, noise,
                4.0 * 1.1664 * noise / std::sqrt(220.0));
    // After the subtraction the sky is at zero: its median within the same error.
    EXPECT_NEAR(estimateBackground(a.visible).level * a.visiblePeak, 0.0, se);
    // The star from the first image's centroid, as in Center.*: 4 standard errors (0.025 px)
    // plus the frame's cut of the map's edge (below 2e-3 px).
    EXPECT_NEAR(a.centerX, p.centerX, 0.027);
    EXPECT_NEAR(a.centerY, p.centerY, 0.027);
    // Without the subtraction the level stays in the image.
    const AlignedPair raw =
        alignImages(readSkyImage(dir / "first.exr"), readSkyImage(dir / "visible.exr"),
                    {.size = 32, .subtractBackground = false});
    EXPECT_NEAR(estimateBackground(raw.visible).level * raw.visiblePeak, 0.2, se + 0.01 * 0.2);
    // The report names both backgrounds and the estimated centre.
    Reconstruction r;
    r.firstBackground = a.firstBackground;
    r.visibleBackground = a.visibleBackground;
    r.backgroundSubtracted = r.centerEstimated = true;
    const std::string report = reportText(r);
    EXPECT_NE(report.find("visible image background: level"), std::string::npos) << report;
    EXPECT_NE(report.find("subtracted"), std::string::npos);
    EXPECT_NE(report.find("centroid of the first image"), std::string::npos);
}

TEST(Center, ANebulaLostInTheNoiseIsAClearError) {
    // The first image: a sky of -1, 0, +1 in turn (median 0, MAD 1, so σ = 1.48) with a bump of
    // height 1 at the centre: no pixel reaches 3σ, so there is no star to find. The error names
    // the file and says what to do; with the star placed at the grid's centre the pair aligns.
    const std::filesystem::path dir =
        std::filesystem::temp_directory_path() / "dustdome_reconstruct_faint";
    std::filesystem::create_directories(dir);
    const int n = 32;
    image::Image faint(n, n, {"Y"}), visible(n, n, {"Y"});
    for (int y = 0; y < n; ++y)
        for (int x = 0; x < n; ++x) {
            const double r2 = (x + 0.5 - 16.0) * (x + 0.5 - 16.0) + (y + 0.5 - 16.0) * (y + 0.5 - 16.0);
            faint.at(x, y, 0) = float(double((x + y) % 3 - 1) + std::exp(-r2 / 50.0));
            visible.at(x, y, 0) = float(std::exp(-r2 / 30.0));
        }
    image::ExrWriteOptions w;
    w.pixelType = image::ExrPixelType::Float;
    image::writeExr(dir / "faint.exr", faint, w);
    image::writeExr(dir / "visible.exr", visible, w);
    const std::string error = dustdome::testing::errorOf([&] {
        alignImages(readSkyImage(dir / "faint.exr"), readSkyImage(dir / "visible.exr"), {.size = n});
    });
    EXPECT_EQ(error.rfind((dir / "faint.exr").string() + ": error: no pixel stands 3 sigma above the background (", 0), 0u)
        << error;
    EXPECT_NE(error.find("--grid-center"), std::string::npos) << error;
    const AlignedPair a = alignImages(readSkyImage(dir / "faint.exr"), readSkyImage(dir / "visible.exr"),
                                      {.size = n, .estimateCenter = false});
    EXPECT_DOUBLE_EQ(a.centerX, 16.0);
    EXPECT_DOUBLE_EQ(a.centerY, 16.0);
}

}  // namespace
}  // namespace dustdome::reconstruct
