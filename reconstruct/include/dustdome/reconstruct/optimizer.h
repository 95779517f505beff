#pragma once
// The reconstruction (paper 001 sections 3.1 and 3.2): fit the axisymmetric maps of
// forward_model.h to two images by minimizing the sum of squared differences.
//
// Where we differ from the paper (docs/reconstruct.md, "Deviations"): L-BFGS-B with exact adjoint
// gradients and non-negativity bounds instead of Powell's method; the maps and the global scalars
// are optimized together; optional total-variation regularization (the paper's suggested cure for
// its block artifacts); the inclination is refined by a scan and a golden-section search around
// the best scan point, each trial a short coarse-level reconstruction, and the loss at every
// trial is reported as the constraint the data put on the angle.
#include "dustdome/reconstruct/forward_model.h"

#include <functional>
#include <optional>
#include <string>
#include <vector>

namespace dustdome::reconstruct {

// An image on the working grid, normalized (the inputs module scales its peak to 1), with
// per-pixel weights (0: masked out, a field star or background).
struct ObservedImage {
    int width = 0, height = 0;
    std::vector<double> values;
    std::vector<double> weights;  // empty: all 1
};

enum class Pipeline {
    Radio,     // paper 001 section 3.2.1: gas from U' (eq. 4), then dust from A (eq. 1)
    Infrared,  // paper 001 section 3.2.2: dust from I (eq. 5), then gas from A (eq. 1)
    // Section 6's future work: after the sequential pipeline, both maps and the scalars are
    // refined together against both images.
    JointRadio,
    JointInfrared,
};
const char* pipelineName(Pipeline p);

struct ProgressEvent {
    std::string stage;  // "gas from radio", "dust from visible", "joint", "inclination search"
    int level = 0;      // 0 finest
    int levels = 0;
    int width = 0, height = 0;  // the image at this level
    int evaluation = 0;
    double loss = 0.0;
};

// The infrared image's dust temperature (docs/reconstruct.md "Infrared"): optically thin grains
// heated by the central star, T(ρ) = temperatureK ρ^exponent with ρ in the map's units (half the
// image side; exponent -2/(4+β) = -0.4 for β = 1, Draine 2011 eq. 24.19), emitting d B_λ(T) at
// the image's wavelength (Kirchhoff). Without it the infrared image is taken to trace the dust
// itself (paper 001 eq. 5).
struct DustTemperature {
    double wavelengthMicron = 70.0;
    double temperatureK = 50.0;  // at ρ = 1
    double exponent = -0.4;
    // B_λ(T(ρ)) / B_λ(T(1)).
    double relativeEmission(double rho) const;
};

struct ReconstructionSettings {
    int levels = 3;  // coarse-to-fine levels (paper 001 section 3.1), each halving map and image
    // Constrain both maps to be symmetric about the equatorial plane, m(r, z) = m(r, -z), as
    // the bipolar nebulae of paper 001 section 2 are: half the unknowns.
    bool equatorialSymmetry = false;
    // Map cells along z per image pixel at each level (r gets half as many over half the extent).
    int mapCellsPerPixel = 1;
    int maxIterations = 80;    // L-BFGS-B iterations per stage and level, at most
    // The final fit's visible stage at the levels finer than the end level (endImageSize), which
    // continues the chosen end's fit there (at most maxIterations). Measured on the test set at
    // 128 px: the visible image fitted better than the true maps would after 15-20 iterations,
    // gaining about 0.5 in χ² (of 16384 pixels) per iteration after 40.
    int finalVisibleIterations = 40;
    int jointIterations = 60;  // the joint refinement at the finest level
    // A stage stops when three iterations lower χ² (in the images' noise) by less than this.
    double convergenceChi2 = 0.1;
    // Solve the visible image's linear scalars (k_e, Φ) exactly at every evaluation (variable
    // projection, forward_model.h LinearScalars) instead of optimizing them with the maps.
    bool solveLinearScalars = true;
    // Scale each map variable by its projection's sensitivity (Jacobi preconditioning).
    bool precondition = true;
    // Starts of the visible stage over the degenerate scalars, a decade apart around the
    // reference (radio: Φ; infrared: k_d), at the coarsest level; the best is continued.
    int scalarStarts = 3;
    // The radio pipeline's visible stage fitted from zero: at its finest level the dust map's
    // overall scale searched along the thin-dust/bright-star degeneracy (k_e and Φ solved at
    // each scale, the scale chosen by χ²) and the fit continued where the objective dropped.
    // Off by default: measured, it rescues fits stranded at the thin end but changes no
    // inclination of the test set and brightens Φ on the ring at 45° (docs/reconstruct.md
    // "The optimization").
    bool dustScaleSearch = false;
    double tvWeight = 0.0;     // total-variation weight on every fitted map (0: none)
    // Total variation on the first image's map in the final fit (not in the angle trials).
    double firstTvWeight = 1e-5;
    double dustTvWeight = 0.0;     // total variation of the visible stage's dust alone
    double dustMassWeight = 0.0;   // dustMass() prior on the visible stage's dust (0: none)
    // dustToGas() prior on the visible stage's dust (0: none): the ends' fits and the final fit
    // of the radio pipeline (docs/reconstruct.md "Priors on the dust": measured, it fits the
    // visible image better than the true maps do and finds Φ within 10%).
    double dustToGasWeight = 1e-3;
    double tvEpsilon = 1e-3;   // smooths |∇m| at 0 so the objective stays differentiable
    ModelOptics optics;
    MarchOptions march;
    std::optional<DustTemperature> dustTemperature;  // infrared pipelines only
    // Fixed angles; unset: orientation from the image covariance's principal axes and
    // inclination from 90° (paper 001 section 3.1), then searched.
    std::optional<double> inclinationDeg, orientationDeg;
    bool refineAngles = true;
    // Search both ends of the axis (orientation + 180°, equivalently i ↔ 180° − i): they give
    // the same first image but not the same visible one.
    bool bothAxisEnds = true;
    // The inclination from the visible image's profile (docs/reconstruct.md "Angles"): the
    // visible stage fitted at the end level at each inclination the first image allows, with
    // the first map fitted there; off: the first image's profile minimum (its golden sections).
    bool inclinationFromVisible = false;
    // Passes of warm starts from the neighbours for the visible profile's trials above the
    // chord of their neighbours (0: none, the default; measured, no inclination of the test set
    // improved: docs/reconstruct.md "Angles").
    int profileWarmPasses = 0;
    // Its best trial and neighbours are continued for this many iterations (0: not).
    int profileRefineIterations = 80;
    double inclinationScanStep = 5.0;  // the scan over [inclinationMin, 90]
    double inclinationMin = 10.0;
    double angleTolerance = 1.0;  // golden-section stopping width (degrees)
    int searchImageSize = 32;    // the scan's trials run at the coarse levels up to this size
    int profileImageSize = 64;   // the inclination profile's level, up to this size (0: finest)
    int endImageSize = 64;       // the axis ends' visible fits, at the level up to this size
    // Which principal axis is the projected symmetry axis: both images' fits at the level up to
    // this size (the search level or finer).
    int axisImageSize = 32;
    // Total variation on the visible stage's free map, the gas, in the infrared pipeline's axis
    // ends' fits (0: none); the radio pipeline's ends carry the dust-to-gas prior.
    double endTvWeight = 1e-5;
    int endIterations = 100;     // L-BFGS-B iterations per level in the axis ends' fits
    int searchIterations = 400;  // L-BFGS-B iterations per stage and level in a trial, at most
    // The inclination interval: trials with χ² − χ²_min ≤ this (4: 95% for one parameter by
    // Wilks' theorem on the profile likelihood).
    double chi2Threshold = 4.0;
    // The images' per-pixel background noise (units of each image's peak), as alignImages
    // measured it (AlignedPair::firstBackground.sigma, with the background mask when one was
    // given); unset: measured here on the images' corners (estimateBackground).
    std::optional<double> backgroundNoiseFirst, backgroundNoiseVisible;
    std::function<void(const ProgressEvent&)> progress;
};

struct ImageFit {
    double loss = 0.0;  // Σ w r² / 2
    double rms = 0.0;   // sqrt(Σ w r² / Σ w), in units of the image's peak
    std::vector<double> rendered;
};

struct AngleTrial {
    double inclinationDeg = 0.0, orientationDeg = 0.0;
    double loss = 0.0;  // the summed loss of both images per pixel after the trial's fit
    double firstLoss = 0.0, visibleLoss = 0.0;  // each image's part of it
    double chi2 = 0.0;  // at the trial's level, in the measured noise (floored at 1e-4)
    double deltaChi2 = 0.0;  // χ² − χ² of the best trial of its profile (see Reconstruction)
    bool converged = false;  // every stage stopped by its Δχ² test, not its iteration budget
};

// An image's sky background (estimateBackground): level and noise per pixel, and from how many
// pixels (0: none, level = sigma = 0).
struct BackgroundEstimate {
    double level = 0.0, sigma = 0.0;
    int pixels = 0;
};

struct Reconstruction {
    Nebula nebula;           // maps at the finest level, scalars
    ImageGeometry geometry;  // of the finest level, with the final angles
    Pipeline pipeline = Pipeline::Radio;
    ImageFit first;    // the radio (U') or infrared image, emission only
    ImageFit visible;  // the Hα image, full model
    // The search (docs/reconstruct.md "Angles"), each trial of the first image alone.
    // orientationProfile: the orientation trials at the search level (Δχ² to their best).
    // inclinationProfile: the profile likelihood in the inclination at the profile level, the
    // scan and the golden section, the map fitted to convergence at every trial (sorted by
    // angle; Δχ² to the best, with the noise below).
    // With settings.inclinationFromVisible the inclination profile is the visible image's
    // (chi2 and deltaChi2 of the visible image alone, at the end level, the first map fitted at
    // each trial), and firstProfile holds the first image's scan (its Δχ² to its best).
    std::vector<AngleTrial> orientationProfile, inclinationProfile, firstProfile;
    // The two ends of the axis (orientation and orientation + 180°) at the chosen inclination:
    // the visible image's fit of each at the end level (visibleLoss, chi2 of the visible image
    // alone), the other end's deltaChi2 against the chosen one (the evidence for the end).
    std::optional<AngleTrial> chosenEnd, otherEnd;
    // The inclinations within Δχ² ≤ chi2Threshold of the best (the profile likelihood
    // interval, maps and scalars profiled out; docs/reconstruct.md "Angles"): from the trials
    // inside, each end where √Δχ² crosses the threshold's root between the outermost trial
    // inside and its neighbour outside (linear interpolation).
    double inclinationLowDeg = 0.0, inclinationHighDeg = 0.0;
    // The Δχ² threshold used: settings' chi2Threshold + 2√2 chi2Scatter, where chi2Scatter is
    // the trials' own scatter of χ² (incomplete convergence), from trials less than 2° apart.
    double chi2Threshold = 4.0, chi2Scatter = 0.0;
    // The per-pixel noise (units of the image's peak, at the full resolution) used for χ²: the
    // background's (estimateBackground), floored by the best trial's residual RMS scaled to the
    // full resolution (model error counted as noise where the data are cleaner than the model).
    double noiseFirst = 0.0, noiseVisible = 0.0;
    double backgroundNoiseFirst = 0.0, backgroundNoiseVisible = 0.0;
    bool converged = false;  // every stage of the final fit stopped by its Δχ² test
    // The two principal axes of the image tried as the projected symmetry axis: each one's
    // orientation and inclination from the search level, then the first and the visible
    // image's χ² at the end level (the lower sum chose the axis).
    struct AxisCandidate {
        double orientationDeg = 0.0, inclinationDeg = 0.0, firstChi2 = 0.0, visibleChi2 = 0.0;
    };
    std::vector<AxisCandidate> axisCandidates;
    // Evaluations and seconds of each part of the reconstruction, in order.
    struct Phase {
        std::string name;
        int evaluations = 0;
        double seconds = 0.0;
    };
    std::vector<Phase> phases;
    double initialOrientationDeg = 0.0;  // from the covariance
    // Filled by the caller that prepared the images (alignImages): the backgrounds subtracted
    // (units of each image's peak) and whether the star's position was estimated.
    BackgroundEstimate firstBackground, visibleBackground;
    bool backgroundSubtracted = false, centerEstimated = false;
    int evaluations = 0;  // forward + adjoint evaluations in all
};

// The sky background of an image: the sigma-clipped median and robust standard deviation
// (1.4826 MAD, clipped at 3σ until stable) of the used pixels outside the circle inscribed in the
// grid (the corners, 21% of a square grid), or of the pixels where `backgroundMask` > 0 when
// given (same size as the image).
BackgroundEstimate estimateBackground(const ObservedImage& img,
                                      const std::vector<double>* backgroundMask = nullptr);

// The nebula's centre (the central star's pixel position, continuous): the intensity centroid
// of the used pixels more than 3σ above the background. The projection of a nebula that is
// symmetric about its equatorial plane is point-symmetric about the star at any inclination and
// orientation (the revolved map at -x equals the one at x), so its centroid is the star; use the
// emission-only image (radio or infrared), which scattering does not skew.
void estimateCenter(const ObservedImage& img, const BackgroundEstimate& background, double& cx,
                    double& cy);

// The orientation of the symmetry axis (volumes::AxisymmetricPlacement convention) from the
// principal axis of the intensity's second moments about (cx, cy) (paper 001 section 3.1).
double principalAxisOrientation(const ObservedImage& img, double centerX, double centerY);

// first: U' (radio, already converted by eq. 3) or I (infrared); visible: A. Both on one grid;
// `pixelSize` in map units (the map spans ±0.5 max(W, H) pixelSize), the star at (cx, cy).
Reconstruction reconstruct(const ObservedImage& first, const ObservedImage& visible, double centerX,
                           double centerY, Pipeline pipeline,
                           const ReconstructionSettings& settings);

// The regularizer of --tv: weight · ∫ sqrt(|∇m|² + ε²) dA / A (forward differences, the mean
// over the map's area), the smoothness paper 001 section 5.2 suggests against block artifacts.
// Adds its gradient to *gradient when given.
double totalVariation(const Map& m, double eps, std::vector<double>* gradient, double weight);

// Priors on the dust of the radio pipeline's visible stage (docs/reconstruct.md "Limits"), each
// weight · a mean over the revolved map's volume V, with its gradient added to *gradient:
//   dustMass:  weight · ∫ d dV / V, the least dust that explains the image (it removes the
//              k_e / dust-screen degeneracy: a screen round the nebula dims all of it alike);
//   dustToGas: weight · ∫ (d − q g)² dV / V with q = ∫ d g dV / ∫ g² dV the fitted dust-to-gas
//              ratio (returned in *ratio), the dust tied to the gas (paper 001 section 2.1:
//              dust "mixed with the ionized gas").
double dustMass(const Map& dust, std::vector<double>* gradient, double weight);
double dustToGas(const Map& dust, const Map& gas, std::vector<double>* gradient, double weight,
                 double* ratio = nullptr);

// Paper 001 eq. 3: U' = 6.85e-10 · ν[GHz] · U[Jy], the Hα-equivalent of a radio image.
double radioToHalpha(double jansky, double frequencyGHz);

}  // namespace dustdome::reconstruct
