// Reconstructions of a known axisymmetric nebula (dustdome/reconstruct/synthetic.h) by both
// pipelines of paper 001 and the joint optimization, with and without noise, at known
// inclinations. Images are 32x32 (levels 8, 16, 32; angle trials at 16) to keep the suite short.
#include "dustdome/reconstruct/outputs.h"
#include "dustdome/reconstruct/synthetic.h"

#include <gtest/gtest.h>

#include <chrono>
#include <iostream>
#include <limits>
#include <random>

namespace dustdome::reconstruct {
namespace {

using synthetic::syntheticPair;

// The paper's image RMS on 128x128 images is 0.0172 and 0.0153 (section 5.2); the target
// is 0.015 of the peak, which noise-free synthetic data must meet.
constexpr double k_targetRms = 0.015;

ReconstructionSettings testSettings() {
    ReconstructionSettings s;
    s.levels = 3;
    s.maxIterations = 60;
    s.searchImageSize = 16;
    s.searchIterations = 60;  // trials converge further than at 128x128, where 40 suffice
    return s;
}

Reconstruction run(const char* what, const synthetic::SyntheticPair& p, Pipeline pipeline,
                   const ReconstructionSettings& s) {
    const auto t0 = std::chrono::steady_clock::now();
    Reconstruction r = reconstruct(p.first, p.visible, p.centerX, p.centerY, pipeline, s);
    std::cout << "[ " << what << " ] i " << r.geometry.inclinationDeg << " (" << r.inclinationLowDeg
              << " to " << r.inclinationHighDeg << ") o " << r.geometry.orientationDeg << " rms "
              << r.first.rms << " / " << r.visible.rms << " gas map error "
              << synthetic::mapError(r.nebula.gas, synthetic::truthGas) << " dust map error "
              << synthetic::mapError(r.nebula.dust, synthetic::truthDust) << " evaluations "
              << r.evaluations << " "
              << std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count()
              << " s\n";
    return r;
}

TEST(Reconstruct, RadioPipelineAtKnownAngles) {
    const auto p = syntheticPair(32, 73.0, 20.0, true);
    ReconstructionSettings s = testSettings();
    s.inclinationDeg = 73.0;
    s.orientationDeg = 20.0;
    const Reconstruction r = run("radio 73", p, Pipeline::Radio, s);
    EXPECT_LT(r.first.rms, k_targetRms);
    EXPECT_LT(r.visible.rms, k_targetRms);
    // The gas is fixed by U' alone (eq. 4): a 16x32 map of the 128x256 truth. Bilinear cells of
    // 1/16 on shells of width 0.15 misrepresent them by (h/w)²/8·2 ≈ 4% in L2; 0.1 allows the
    // cells the images do not constrain (near the axis, where the revolved volume is small).
    EXPECT_LT(synthetic::mapError(r.nebula.gas, synthetic::truthGas), 0.1);
    // The dust is not identified by these data: the visible image is fitted to 0.0012 of its
    // peak (measured) by a dust map 68% off the truth (measured), and not even its column along the
    // line of sight (the emission-only projection of the dust, compared after the best scale, since
    // Φ and the dust trade in the scattered light; measured 55% off) is the truth's. Two different
    // dust maps explain the same image: one image gives one number per pixel for absorption and
    // scattering together (docs/reconstruct.md, "Limits"). Should this ever become identifiable,
    // the docs must change with these bounds.
    EXPECT_LT(r.visible.rms, 0.0015);
    EXPECT_GT(synthetic::mapError(r.nebula.dust, synthetic::truthDust), 0.5);
    Nebula fitted, truth;
    fitted.gas = r.nebula.dust;
    truth.gas = synthetic::truthNebula().dust;
    const std::vector<double> a = renderImage(fitted, r.geometry, ModelTerms::EmissionOnly),
                              b = renderImage(truth, r.geometry, ModelTerms::EmissionOnly);
    double ab = 0.0, aa = 0.0, bb = 0.0;
    for (std::size_t i = 0; i < a.size(); ++i) {
        ab += a[i] * b[i];
        aa += a[i] * a[i];
        bb += b[i] * b[i];
    }
    const double columnError = std::sqrt(std::max(0.0, bb - ab * ab / aa) / bb);
    std::cout << "[ radio 73 ] dust column error " << columnError << "\n";
    EXPECT_GT(columnError, 0.3);
}

// The dust scale search (ReconstructionSettings::dustScaleSearch, off by default; measured in
// docs/reconstruct.md "Making the visible trials' fits reliable") on the same pair: it moves a
// fit only where the objective drops, so the fit meets RadioPipelineAtKnownAngles' targets
// with it too (the comparison with the fit without it is printed: the final fit continues
// either start on its own path, so neither is bound to end lower).
TEST(Reconstruct, DustScaleSearchKeepsTheFitAtKnownAngles) {
    const auto p = syntheticPair(32, 73.0, 20.0, true);
    ReconstructionSettings s = testSettings();
    s.inclinationDeg = 73.0;
    s.orientationDeg = 20.0;
    const Reconstruction off = run("radio 73, scale search off", p, Pipeline::Radio, s);
    s.dustScaleSearch = true;
    const Reconstruction on = run("radio 73, scale search on", p, Pipeline::Radio, s);
    std::cout << "[ scale search ] visible RMS " << off.visible.rms << " -> " << on.visible.rms
              << ", Phi " << off.nebula.scalars.starLuminosity << " -> "
              << on.nebula.scalars.starLuminosity << "\n";
    EXPECT_LT(on.visible.rms, 0.0015);
    EXPECT_LT(synthetic::mapError(on.nebula.gas, synthetic::truthGas), 0.1);
}

TEST(Reconstruct, EquatorialSymmetryMirrorsBothMapsAndStillFits) {
    // The truth is symmetric about its equator; constrained so, the fit keeps both maps exactly
    // mirrored (each variable sets two cells, its gradient sums theirs) and reaches the target.
    const auto p = syntheticPair(32, 73.0, 20.0, true);
    ReconstructionSettings s = testSettings();
    s.inclinationDeg = 73.0;
    s.orientationDeg = 20.0;
    s.equatorialSymmetry = true;
    const Reconstruction r = run("radio 73 symmetric", p, Pipeline::Radio, s);
    for (const Map* m : {&r.nebula.gas, &r.nebula.dust})
        for (int iz = 0; iz < m->nz; ++iz)
            for (int ir = 0; ir < m->nr; ++ir)
                ASSERT_EQ(m->at(ir, iz), m->at(ir, m->nz - 1 - iz)) << ir << " " << iz;
    EXPECT_LT(r.first.rms, k_targetRms);
    EXPECT_LT(r.visible.rms, k_targetRms);
    EXPECT_LT(synthetic::mapError(r.nebula.gas, synthetic::truthGas), 0.1);  // as above
}

TEST(Reconstruct, InfraredPipelineAtKnownAngles) {
    const auto p = syntheticPair(32, 90.0, -30.0, false);
    ReconstructionSettings s = testSettings();
    s.inclinationDeg = 90.0;
    s.orientationDeg = -30.0;
    const Reconstruction r = run("infrared 90", p, Pipeline::Infrared, s);
    EXPECT_LT(r.first.rms, k_targetRms);
    EXPECT_LT(r.visible.rms, k_targetRms);
    // The dust from I (eq. 5): as the gas above, with a narrower torus (w = 0.12, ≈ 6%).
    EXPECT_LT(synthetic::mapError(r.nebula.dust, synthetic::truthDust), 0.1);
    // The gas from A through the fixed dust: its errors add to the dust's.
    EXPECT_LT(synthetic::mapError(r.nebula.gas, synthetic::truthGas), 0.3);
}

// The inclination search on the radio pipeline at 50°, 73° and 90°, noise-free and with 1%
// noise (the test 7). What is asserted is what the method guarantees; the errors are
// printed and recorded in docs/reconstruct.md ("Limits"): with the maps free, the data bound
// the inclination from below (the emission image cannot be fitted below about the truth) but
// fit almost equally well above it, so the estimate and its interval are biased by the model's
// discretisation at the trial level, not set by the noise alone.
struct InclinationCase {
    double inclination, noise;
};
void PrintTo(const InclinationCase& c, std::ostream* os) {
    *os << "truth " << c.inclination << " deg, noise " << 100.0 * c.noise << "%";
}
class InclinationSearch : public ::testing::TestWithParam<InclinationCase> {};

TEST_P(InclinationSearch, ReportsAChiSquaredIntervalFromTheNoise) {
    const auto [truth, noise] = GetParam();
    const auto p = syntheticPair(32, truth, 20.0, true, noise, 3);
    const Reconstruction r =
        run(("radio search " + std::to_string(int(truth)) + (noise > 0.0 ? " noise" : "")).c_str(),
            p, Pipeline::Radio, testSettings());
    std::cout << "[ inclination ] truth " << truth << " noise " << noise << ": estimate "
              << r.geometry.inclinationDeg << " error " << r.geometry.inclinationDeg - truth
              << " interval " << r.inclinationLowDeg << " to " << r.inclinationHighDeg
              << " (delta chi2 <= " << r.chi2Threshold << ", trial scatter " << r.chi2Scatter
              << ", noise " << r.noiseFirst << " / " << r.noiseVisible << ")\n";
    // The fit at the chosen angle explains the data: to the target without noise, and to the
    // noise with it (512 + 3 unknowns for 1024 pixels per image: at least sqrt(1/2) of it).
    if (noise == 0.0) {
        EXPECT_LT(r.first.rms, k_targetRms);
        EXPECT_LT(r.visible.rms, k_targetRms);
    } else {
        EXPECT_GT(r.visible.rms, std::sqrt(0.5) * noise);
        EXPECT_LT(r.visible.rms, 1.5 * noise);
    }
    // The χ² uses the measured background noise (the corners, ≈ 220 pixels; 4 standard errors
    // of the 1.4826 MAD, 1.1664 σ/√N), floored by the residual variance of the best trial.
    EXPECT_NEAR(r.backgroundNoiseFirst, noise, 4.0 * 1.1664 * noise / std::sqrt(220.0) + 1e-12);
    EXPECT_NEAR(r.backgroundNoiseVisible, noise, 4.0 * 1.1664 * noise / std::sqrt(220.0) + 1e-12);
    EXPECT_GE(r.noiseFirst, r.backgroundNoiseFirst);
    EXPECT_GE(r.noiseVisible, r.backgroundNoiseVisible);
    // The interval: every trial inside has Δχ² within the threshold, every one outside beyond
    // it; the best trial (Δχ² = 0) is the estimate and lies inside; the threshold is Wilks' 4
    // plus the trials' own scatter.
    EXPECT_GE(r.chi2Threshold, 4.0);
    EXPECT_LE(r.inclinationLowDeg, r.geometry.inclinationDeg);
    EXPECT_GE(r.inclinationHighDeg, r.geometry.inclinationDeg);
    ASSERT_GE(r.inclinationProfile.size(), 9u);  // the 10° scan from 10° to 90° at least
    for (const AngleTrial& t : r.inclinationProfile) {
        EXPECT_GE(t.deltaChi2, 0.0);
        const bool inside =
            t.inclinationDeg >= r.inclinationLowDeg && t.inclinationDeg <= r.inclinationHighDeg;
        if (!inside) {
            EXPECT_GT(t.deltaChi2, r.chi2Threshold) << t.inclinationDeg;
        }
        if (t.inclinationDeg == r.geometry.inclinationDeg) {
            EXPECT_EQ(t.deltaChi2, 0.0);
        }
    }
    // The emission image rejects inclinations far below the truth (an axisymmetric projection
    // cannot be deprojected at much less than its inclination, Rybicki 1987): the 10° trial,
    // and every trial 30° or more below the truth, lies outside the interval.
    for (const AngleTrial& t : r.inclinationProfile)
        if (t.inclinationDeg <= truth - 30.0) {
            EXPECT_GT(t.deltaChi2, r.chi2Threshold) << t.inclinationDeg;
        }
    // The covariance's principal axis starts the orientation within the golden search's ±15°;
    // at 90° the two ends of the axis are one nebula, mirrored, so o + 180° is right too.
    EXPECT_NEAR(truth == 90.0 ? std::remainder(r.geometry.orientationDeg - 20.0, 180.0)
                              : r.geometry.orientationDeg - 20.0,
                0.0, 3.0);
}

INSTANTIATE_TEST_SUITE_P(Reconstruct, InclinationSearch,
                         ::testing::Values(InclinationCase{50.0, 0.0}, InclinationCase{50.0, 0.01},
                                           InclinationCase{73.0, 0.0}, InclinationCase{73.0, 0.01},
                                           InclinationCase{90.0, 0.0},
                                           InclinationCase{90.0, 0.01}),
                         [](const ::testing::TestParamInfo<InclinationCase>& param) {
                             // Test names such as "Truth73Noise1Percent" (CTest lists them).
                             return "Truth" + std::to_string(int(param.param.inclination)) +
                                    (param.param.noise > 0.0
                                         ? "Noise" + std::to_string(int(std::lround(100.0 * param.param.noise))) + "Percent"
                                         : std::string("NoiseFree"));
                         });

// Why the first image's profile can be fooled (docs/reconstruct.md "Why the first image's
// profile is fooled"): an axisymmetric body seen at i is matched by others at larger
// inclinations up to positivity (Rybicki 1987), so the emission image bounds the inclination
// from below only. The synthetic pair at 73° (noise-free), its first image fitted alone at fixed
// angles without a prior: at 80° as well as at the truth, to within what 1% noise could tell
// apart (Δχ² < 4, Wilks), while 15° below the truth the fit fails by far more.
TEST(Reconstruct, FirstImageAloneBoundsTheInclinationFromBelowOnly) {
    const auto p = syntheticPair(32, 73.0, 20.0, true);
    const auto firstRms = [&](double inclination) {
        ReconstructionSettings s = testSettings();
        s.inclinationDeg = inclination;
        s.orientationDeg = 20.0;
        s.firstTvWeight = 0.0;
        s.maxIterations = 400;
        const Reconstruction r =
            reconstruct(p.first, p.visible, p.centerX, p.centerY, Pipeline::Radio, s);
        return r.first.rms;
    };
    const double atTruth = firstRms(73.0), above = firstRms(80.0), below = firstRms(58.0);
    std::cout << "[ first image alone ] rms at 58, 73, 80 deg: " << below << ", " << atTruth << ", "
              << above << "\n";
    // Δχ² at 1% noise between two fits of N pixels: N (rms_a² - rms_b²) / σ².
    const double pixels = 32.0 * 32.0, sigma2 = 1e-4;
    EXPECT_LT(pixels * std::abs(above * above - atTruth * atTruth) / sigma2, 4.0);
    EXPECT_GT(pixels * (below * below - atTruth * atTruth) / sigma2, 4.0);
}

// --inclination-from visible (docs/reconstruct.md "Angles" item 6): the visible image's profile,
// the first image's scan kept beside it, both in the report; the interval relations of the
// first image's profile hold for it (its Δχ² is the visible image's alone).
TEST(Reconstruct, InclinationFromTheVisibleImage) {
    const auto p = syntheticPair(32, 73.0, 20.0, true, 0.01, 3);
    ReconstructionSettings s = testSettings();
    s.inclinationFromVisible = true;
    const Reconstruction r = run("radio search, visible profile", p, Pipeline::Radio, s);
    ASSERT_FALSE(r.firstProfile.empty());
    ASSERT_GE(r.inclinationProfile.size(), 3u);
    EXPECT_GE(r.chi2Threshold, 4.0);
    EXPECT_LE(r.inclinationLowDeg, r.geometry.inclinationDeg);
    EXPECT_GE(r.inclinationHighDeg, r.geometry.inclinationDeg);
    double best = std::numeric_limits<double>::infinity();
    for (const AngleTrial& t : r.inclinationProfile) {
        EXPECT_GE(t.deltaChi2, 0.0);
        best = std::min(best, t.deltaChi2);
        const bool inside =
            t.inclinationDeg >= r.inclinationLowDeg && t.inclinationDeg <= r.inclinationHighDeg;
        if (!inside) {
            EXPECT_GT(t.deltaChi2, r.chi2Threshold) << t.inclinationDeg;
        }
    }
    EXPECT_EQ(best, 0.0);
    // Every visible trial is at an inclination the first image allows (its Δχ² within 1e4).
    for (const AngleTrial& t : r.inclinationProfile) {
        bool allowed = false;
        for (const AngleTrial& f : r.firstProfile)
            allowed = allowed ||
                      (std::abs(f.inclinationDeg - t.inclinationDeg) < 1e-9 && f.deltaChi2 <= 1e4);
        EXPECT_TRUE(allowed || t.inclinationDeg == r.chosenEnd->inclinationDeg) << t.inclinationDeg;
    }
    const std::string report = reportText(r);
    EXPECT_NE(report.find("inclination profile of the visible image"), std::string::npos);
    EXPECT_NE(report.find("inclination scan of the first image"), std::string::npos);
}

TEST(Reconstruct, InfraredPipelineWithNoiseSearchesTheInclination) {
    const double noise = 0.01;
    const auto p = syntheticPair(32, 90.0, 60.0, false, noise, 3);
    const Reconstruction r = run("infrared 90 noise", p, Pipeline::Infrared, testSettings());
    // A fit to noisy data cannot do much better than the noise (it has fewer unknowns, 512 map
    // cells, than pixels, 1024, so at most sqrt(1/2) of it) and must not do much worse.
    EXPECT_GT(r.visible.rms, std::sqrt(0.5) * noise);
    EXPECT_LT(r.visible.rms, k_targetRms);
    EXPECT_LT(r.first.rms, k_targetRms);
    // The axis within 3° of the truth's; at i = 90° its two ends are one nebula, mirrored
    // (axisymmetric.h), so o and o + 180° are both right.
    EXPECT_NEAR(std::remainder(r.geometry.orientationDeg - 60.0, 180.0), 0.0, 3.0);
}

TEST(Reconstruct, JointOptimizationImprovesOnTheSequentialPipeline) {
    const auto p = syntheticPair(32, 73.0, 20.0, true);
    ReconstructionSettings s = testSettings();
    s.inclinationDeg = 73.0;
    s.orientationDeg = 20.0;
    const Reconstruction seq = run("radio 73", p, Pipeline::Radio, s);
    const Reconstruction joint = run("joint radio 73", p, Pipeline::JointRadio, s);
    // The joint stage starts from the sequential result and keeps the best point it evaluates.
    EXPECT_LE(joint.first.loss + joint.visible.loss, seq.first.loss + seq.visible.loss);
    EXPECT_LT(joint.visible.rms, k_targetRms);
    EXPECT_LT(joint.first.rms, k_targetRms);
}

TEST(Reconstruct, PrincipalAxisOfAnElongatedImage) {
    // An ellipse elongated along the axis at o = 30° (axisymmetric.h: the axis (-sin o, cos o)).
    ObservedImage img{41, 41, std::vector<double>(41 * 41, 0.0), {}};
    const double o = 30.0 * M_PI / 180.0;
    for (int y = 0; y < 41; ++y)
        for (int x = 0; x < 41; ++x) {
            const double X = x + 0.5 - 20.5, Y = -(y + 0.5 - 20.5);
            const double along = -std::sin(o) * X + std::cos(o) * Y,
                         across = std::cos(o) * X + std::sin(o) * Y;
            img.values[std::size_t(y * 41 + x)] =
                std::exp(-along * along / 50.0 - across * across / 8.0);
        }
    // The 41-px window cuts the long axis (σ = 5) at 4σ, where the Gaussian is e^-8 ≈ 3e-4 of
    // its peak: the second moments, and the angle, are off by that order (radians).
    EXPECT_NEAR(principalAxisOrientation(img, 20.5, 20.5), 30.0, 3e-4 * 180.0 / M_PI);
}

TEST(Reconstruct, TheCallersBackgroundNoiseIsTheChiSquaredNoise) {
    // dustdome reconstruct passes the alignment's noise (measured with the background mask);
    // unset, reconstruct() measures the images' corners. 2% noise on a 16x16 pair, fixed angles
    // (the angle search then floors the χ² noise by the fit's residual: covered above).
    const auto p = syntheticPair(16, 73.0, 20.0, true, 0.02, 5);
    ReconstructionSettings s = testSettings();
    s.levels = 1;
    s.maxIterations = 5;
    s.inclinationDeg = 73.0;
    s.orientationDeg = 20.0;
    const Reconstruction measured = reconstruct(p.first, p.visible, p.centerX, p.centerY, Pipeline::Radio, s);
    EXPECT_DOUBLE_EQ(measured.backgroundNoiseFirst, estimateBackground(p.first).sigma);
    EXPECT_DOUBLE_EQ(measured.backgroundNoiseVisible, estimateBackground(p.visible).sigma);
    s.backgroundNoiseFirst = 0.03;
    s.backgroundNoiseVisible = 0.05;
    const Reconstruction given = reconstruct(p.first, p.visible, p.centerX, p.centerY, Pipeline::Radio, s);
    EXPECT_DOUBLE_EQ(given.backgroundNoiseFirst, 0.03);
    EXPECT_DOUBLE_EQ(given.backgroundNoiseVisible, 0.05);
}

TEST(Reconstruct, RadioToHalphaIsEquationThree) {
    EXPECT_DOUBLE_EQ(radioToHalpha(2.0, 5.0), 6.85e-10 * 5.0 * 2.0);
}

}  // namespace
}  // namespace dustdome::reconstruct

namespace dustdome::reconstruct {
namespace {

TEST(Reconstruct, TotalVariationGradientMatchesFiniteDifferences) {
    std::mt19937 rng(9);
    std::uniform_real_distribution<double> u(0.0, 1.0);
    Map m(5, 8, 1.0, 1.0);
    for (double& v : m.values) v = u(rng);
    std::vector<double> g(m.size(), 0.0);
    const double eps = 1e-2, w = 0.3;
    totalVariation(m, eps, &g, w);
    for (std::size_t i = 0; i < m.size(); ++i) {
        const double h = 1e-6, v0 = m.values[i];
        m.values[i] = v0 + h;
        const double plus = totalVariation(m, eps, nullptr, w);
        m.values[i] = v0 - h;
        const double minus = totalVariation(m, eps, nullptr, w);
        m.values[i] = v0;
        // Central differences: h² |f'''| / 6 with |f'''| ≲ w / (ε² cell²)·area ≈ 1e-8.
        EXPECT_NEAR(g[i], (plus - minus) / (2.0 * h), 1e-6) << "cell " << i;
    }
    // A constant map has only the ε floor: w ε.
    const Map flat(5, 8, 1.0, 1.0, 0.7);
    EXPECT_NEAR(totalVariation(flat, eps, nullptr, w), w * eps, 1e-15);
}

TEST(Reconstruct, TotalVariationSmoothsTheMapFittedToNoisyData) {
    const auto p = syntheticPair(32, 90.0, 0.0, true, 0.02, 4);
    ReconstructionSettings s = testSettings();
    s.inclinationDeg = 90.0;
    s.orientationDeg = 0.0;
    const Reconstruction plain =
        reconstruct(p.first, p.visible, p.centerX, p.centerY, Pipeline::Radio, s);
    s.tvWeight = 1e-4;
    const Reconstruction smooth =
        reconstruct(p.first, p.visible, p.centerX, p.centerY, Pipeline::Radio, s);
    const double tvPlain = totalVariation(plain.nebula.gas, 1e-3, nullptr, 1.0);
    const double tvSmooth = totalVariation(smooth.nebula.gas, 1e-3, nullptr, 1.0);
    std::cout << "[ tv ] gas TV " << tvPlain << " -> " << tvSmooth << ", map error "
              << synthetic::mapError(plain.nebula.gas, synthetic::truthGas) << " -> "
              << synthetic::mapError(smooth.nebula.gas, synthetic::truthGas) << ", rms "
              << plain.first.rms << " -> " << smooth.first.rms << "\n";
    EXPECT_LT(tvSmooth, tvPlain);
    // With 2% noise the unregularized gas map follows the noise; TV brings it closer to the
    // truth (measured 0.127 -> 0.085).
    EXPECT_LT(synthetic::mapError(smooth.nebula.gas, synthetic::truthGas),
              synthetic::mapError(plain.nebula.gas, synthetic::truthGas));
    // The regularized fit still explains the data to about the noise.
    EXPECT_LT(smooth.first.rms, 1.5 * 0.02);
}

}  // namespace
}  // namespace dustdome::reconstruct
