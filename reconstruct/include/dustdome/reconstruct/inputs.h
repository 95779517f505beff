#pragma once
// The reconstruction's input images: FITS (cfitsio, with its linear WCS where present), OpenEXR
// and PNG, aligned and resampled onto one working grid, with masks (docs/reconstruct.md).
#include "dustdome/reconstruct/optimizer.h"

#include <filesystem>
#include <optional>
#include <string>
#include <vector>

namespace dustdome::reconstruct {

// The linear part of a FITS WCS (CRPIX, CRVAL, and CD or CDELT/CROTA2), degrees. Near the
// reference point the TAN projection is this linear map to within (field/radian)², 1e-7 for the
// arcminute fields of planetary nebulae.
struct LinearWcs {
    double crpix[2] = {0.0, 0.0};                // 1-based FITS pixel of the reference point
    double crval[2] = {0.0, 0.0};                // RA, Dec of it (deg)
    double cd[2][2] = {{1.0, 0.0}, {0.0, 1.0}};  // deg per pixel
    // Sky (RA, Dec) of a FITS pixel position (1-based, row 1 at the bottom), and back.
    void toSky(double i, double j, double& ra, double& dec) const;
    void toPixel(double ra, double dec, double& i, double& j) const;
    double pixelScaleDeg() const;  // sqrt|det CD|
};

struct SkyImage {
    std::filesystem::path file;
    int width = 0, height = 0;
    std::vector<double> values;  // row-major, top row first (FITS rows are flipped on reading)
    std::optional<LinearWcs> wcs;
};

// By extension: .fits/.fit/.fts (the primary HDU's 2D image, or the first image extension),
// .exr (channel Y, else the mean of R, G, B, else the first), .png (Y, else the mean of R, G, B).
// Throws dustdome::InputError naming the file: unreadable, not 2D, no pixels, NaN or infinite
// pixels (with their count and the first), or empty (no pixel above zero).
SkyImage readSkyImage(const std::filesystem::path& file);
// A mask: the same formats; pixels > 0 are used, 0 are masked out (field stars, background).
SkyImage readMask(const std::filesystem::path& file);

struct AlignmentOptions {
    int size = 128;  // the working grid, size x size
    // Paper 001 eq. 3 for radio images (GHz): the first image is U [Jy] and becomes U'.
    std::optional<double> radioFrequencyGHz;
    // Subtract each image's sky background (estimateBackground on the working grid: the
    // sigma-clipped median outside the inscribed circle, or where the background mask is > 0).
    bool subtractBackground = true;
    // Place the star at the first image's centroid (estimateCenter) instead of the grid's centre.
    bool estimateCenter = true;
};

struct AlignedPair {
    ObservedImage first, visible;         // each normalized to its peak over the unmasked pixels
    double centerX = 0.0, centerY = 0.0;  // the star: estimated, or the working grid's centre
    double firstPeak = 0.0, visiblePeak = 0.0;  // the scale divided out (U' after eq. 3)
    // The backgrounds found (and subtracted when asked), in units of the image's peak: level and
    // noise per working pixel.
    BackgroundEstimate firstBackground, visibleBackground;
    double overlap = 0.0;           // fraction of the working grid that both images cover
    double pixelScaleArcsec = 0.0;  // of the working grid, where the visible image has a WCS
};

// The working grid covers the visible image's field (its larger side, centred). With WCS in both
// files, the first image is placed on it through the sky coordinates; otherwise both images are
// taken to cover the same field. Each working pixel averages its source pixels (supersampled).
// Pixels outside an image, or masked, get weight 0. Throws dustdome::InputError naming the first
// image when the two do not overlap.
// Background masks (> 0: sky without nebula or stars), when given, are resampled like the images
// and used instead of the corners.
AlignedPair alignImages(const SkyImage& first, const SkyImage& visible,
                        const AlignmentOptions& options, const SkyImage* firstMask = nullptr,
                        const SkyImage* visibleMask = nullptr,
                        const SkyImage* backgroundMask = nullptr);

}  // namespace dustdome::reconstruct
