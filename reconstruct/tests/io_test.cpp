// Inputs (FITS with WCS, EXR, PNG; alignment, masks, errors) and outputs (maps, volumes, show).
#include "dustdome/reconstruct/inputs.h"
#include "dustdome/reconstruct/outputs.h"

#include "dustdome/image/exr.h"
#include "dustdome/image/png.h"
#include "dustdome/testing/error_of.h"
#include "dustdome/timeline/show.h"
#include "dustdome/volumes/volume_io.h"

#include "dustdome/reconstruct/synthetic.h"

#include <fitsio.h>
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>

namespace dustdome::reconstruct {
namespace {

namespace fs = std::filesystem;

fs::path tempDir(const std::string& name) {
    const fs::path d = fs::temp_directory_path() / ("dustdome_reconstruct_" + name);
    fs::remove_all(d);
    fs::create_directories(d);
    return d;
}

// A FITS image whose pixel (i, j) (1-based, row 1 at the bottom) holds f(i, j), with a WCS of
// `scale` degrees per pixel, reference pixel `crpix` at (ra, dec).
void writeFits(const fs::path& file, int w, int h, const std::function<double(int, int)>& f,
               double scale, double crpix1, double crpix2, double ra, double dec, bool cd = false) {
    fs::remove(file);
    fitsfile* fp = nullptr;
    int status = 0;
    fits_create_file(&fp, file.string().c_str(), &status);
    long naxes[2] = {w, h};
    fits_create_img(fp, DOUBLE_IMG, 2, naxes, &status);
    std::vector<double> v(std::size_t(w) * std::size_t(h));
    for (int j = 1; j <= h; ++j)
        for (int i = 1; i <= w; ++i)
            v[std::size_t(j - 1) * std::size_t(w) + std::size_t(i - 1)] = f(i, j);
    long first[2] = {1, 1};
    fits_write_pix(fp, TDOUBLE, first, long(v.size()), v.data(), &status);
    char ctype1[] = "RA---TAN", ctype2[] = "DEC--TAN";
    fits_update_key(fp, TSTRING, "CTYPE1", ctype1, nullptr, &status);
    fits_update_key(fp, TSTRING, "CTYPE2", ctype2, nullptr, &status);
    fits_update_key(fp, TDOUBLE, "CRPIX1", &crpix1, nullptr, &status);
    fits_update_key(fp, TDOUBLE, "CRPIX2", &crpix2, nullptr, &status);
    fits_update_key(fp, TDOUBLE, "CRVAL1", &ra, nullptr, &status);
    fits_update_key(fp, TDOUBLE, "CRVAL2", &dec, nullptr, &status);
    double east = -scale, north = scale, zero = 0.0;  // RA grows to the left (east)
    if (cd) {
        fits_update_key(fp, TDOUBLE, "CD1_1", &east, nullptr, &status);
        fits_update_key(fp, TDOUBLE, "CD1_2", &zero, nullptr, &status);
        fits_update_key(fp, TDOUBLE, "CD2_1", &zero, nullptr, &status);
        fits_update_key(fp, TDOUBLE, "CD2_2", &north, nullptr, &status);
    } else {
        fits_update_key(fp, TDOUBLE, "CDELT1", &east, nullptr, &status);
        fits_update_key(fp, TDOUBLE, "CDELT2", &north, nullptr, &status);
    }
    fits_close_file(fp, &status);
    ASSERT_EQ(status, 0);
}

// A Gaussian spot on the sky at (ra0, dec0) of width `sigma` degrees.
double spot(const LinearWcs& w, double i, double j, double ra0, double dec0, double sigma) {
    double ra, dec;
    w.toSky(i, j, ra, dec);
    const double dx = (ra - ra0) * std::cos(dec0 * M_PI / 180.0), dy = dec - dec0;
    return std::exp(-(dx * dx + dy * dy) / (2.0 * sigma * sigma));
}

TEST(ReconstructInputs, FitsWithWcsIsAlignedOnTheSky) {
    const fs::path dir = tempDir("fits");
    // HST-like visible image (0.05"/px, 80x80) and a coarser infrared one (0.13"/px, 40x40,
    // CD matrix) whose reference pixel is elsewhere; one spot, off-centre, seen by both.
    const double ra = 150.0, dec = 30.0, arcsec = 1.0 / 3600.0;
    const double ra0 = ra + 0.4 * arcsec / std::cos(dec * M_PI / 180.0), dec0 = dec - 0.3 * arcsec;
    LinearWcs wv, wf;
    wv.crpix[0] = 40.5;
    wv.crpix[1] = 40.5;
    wv.crval[0] = ra;
    wv.crval[1] = dec;
    wv.cd[0][0] = -0.05 * arcsec;
    wv.cd[1][1] = 0.05 * arcsec;
    wv.cd[0][1] = wv.cd[1][0] = 0.0;
    wf = wv;
    wf.crpix[0] = 12.0;
    wf.crpix[1] = 25.0;
    wf.cd[0][0] = -0.13 * arcsec;
    wf.cd[1][1] = 0.13 * arcsec;
    const double sigma = 0.3 * arcsec;
    writeFits(
        dir / "visible.fits", 80, 80,
        [&](int i, int j) { return 2.0 * spot(wv, i, j, ra0, dec0, sigma); }, 0.05 * arcsec, 40.5,
        40.5, ra, dec);
    writeFits(
        dir / "ir.fits", 40, 40,
        [&](int i, int j) { return 5.0 * spot(wf, i, j, ra0, dec0, sigma); }, 0.13 * arcsec, 12.0,
        25.0, ra, dec, true);
    const SkyImage vis = readSkyImage(dir / "visible.fits");
    const SkyImage ir = readSkyImage(dir / "ir.fits");
    ASSERT_TRUE(vis.wcs && ir.wcs);
    EXPECT_NEAR(ir.wcs->pixelScaleDeg() / arcsec, 0.13, 1e-12);
    const AlignedPair p = alignImages(ir, vis, {.size = 40});
    EXPECT_NEAR(p.pixelScaleArcsec, 0.1, 1e-12);  // 80 px of 0.05" on 40 px
    // Both spots land on the same working pixel: their centroids agree to a fraction of it.
    const auto centroid = [](const ObservedImage& im, double& cx, double& cy) {
        double s = 0, sx = 0, sy = 0;
        for (int y = 0; y < im.height; ++y)
            for (int x = 0; x < im.width; ++x) {
                const double v = im.values[std::size_t(y * im.width + x)] *
                                 im.weights[std::size_t(y * im.width + x)];
                s += v;
                sx += v * (x + 0.5);
                sy += v * (y + 0.5);
            }
        cx = sx / s;
        cy = sy / s;
    };
    double fx, fy, vx, vy;
    centroid(p.first, fx, fy);
    centroid(p.visible, vx, vy);
    // The spot is 0.4" east (left, CD1_1 < 0) and 0.3" south (down) of the centre: 4 and 3 px.
    EXPECT_NEAR(vx, 20.0 - 4.0, 0.05);
    EXPECT_NEAR(vy, 20.0 + 3.0, 0.05);
    // Resampling the coarser image (1.3 working px per source px, bilinear) blurs but does not
    // move the spot: 0.1 working px.
    EXPECT_NEAR(fx, vx, 0.1);
    EXPECT_NEAR(fy, vy, 0.1);
    EXPECT_NEAR(p.visiblePeak, 2.0, 0.1);
    // The infrared field (40 x 0.13" = 5.2") covers only part of the visible one: masked.
    EXPECT_GT(p.overlap, 0.5);
    EXPECT_LT(p.overlap, 1.0);
}

TEST(ReconstructInputs, ClearErrorsForNaNEmptyAndDisjointImages) {
    const fs::path dir = tempDir("errors");
    writeFits(
        dir / "nan.fits", 4, 3, [](int i, int j) { return i == 2 && j == 3 ? std::nan("") : 1.0; },
        1e-5, 1, 1, 10, 0);
    EXPECT_EQ(dustdome::testing::errorOf([&] { readSkyImage(dir / "nan.fits"); }),
              (dir / "nan.fits").string() +
                  ": error: 1 pixels are NaN or infinite, the first at pixel (1, 0) (x right, y "
                  "down from the top left); mask or fill them before reconstructing");
    writeFits(
        dir / "zero.fits", 4, 4, [](int, int) { return 0.0; }, 1e-5, 1, 1, 10, 0);
    EXPECT_EQ(dustdome::testing::errorOf([&] { readSkyImage(dir / "zero.fits"); }),
              (dir / "zero.fits").string() + ": error: the image is empty (no pixel above zero)");
    writeFits(
        dir / "a.fits", 8, 8, [](int, int) { return 1.0; }, 1e-5, 4, 4, 10, 0);
    writeFits(
        dir / "b.fits", 8, 8, [](int, int) { return 1.0; }, 1e-5, 4, 4, 11, 0);  // 1° away
    const SkyImage a = readSkyImage(dir / "a.fits"), b = readSkyImage(dir / "b.fits");
    EXPECT_EQ(dustdome::testing::errorOf([&] { alignImages(b, a, {.size = 8}); }),
              (dir / "b.fits").string() + ": error: the image does not overlap " +
                  (dir / "a.fits").string() + " on the sky (their WCS place them apart)");
    EXPECT_EQ(dustdome::testing::errorOf([&] { readSkyImage(dir / "image.jpg"); }),
              (dir / "image.jpg").string() +
                  ": error: unknown image format '.jpg' (FITS .fits/.fit/.fts, .exr or .png)");
}

TEST(ReconstructInputs, ExrAndPngWithoutWcsCoverTheSameFieldAndMasksExcludePixels) {
    const fs::path dir = tempDir("exr");
    image::Image vis(64, 64, {"Y"}), gas(32, 32, {"R", "G", "B"}), mask(64, 64, {"Y"});
    for (int y = 0; y < 64; ++y)
        for (int x = 0; x < 64; ++x) {
            vis.at(x, y, 0) = float(1.0 + x);
            mask.at(x, y, 0) = x < 8 ? 0.0f : 1.0f;  // a field star's column
        }
    for (int y = 0; y < 32; ++y)
        for (int x = 0; x < 32; ++x)
            for (int c = 0; c < 3; ++c) gas.at(x, y, std::size_t(c)) = float(0.5 + y);
    image::writeExr(dir / "vis.exr", vis);
    image::writePng(dir / "mask.png", mask);
    image::ExrWriteOptions f;
    f.pixelType = image::ExrPixelType::Float;
    image::writeExr(dir / "gas.exr", gas, f);
    const SkyImage v = readSkyImage(dir / "vis.exr"), g = readSkyImage(dir / "gas.exr");
    const SkyImage m = readMask(dir / "mask.png");
    const AlignedPair p = alignImages(g, v,
                                      {.size = 16,
                                       .radioFrequencyGHz = 5.0,
                                       .subtractBackground = false,  // ramps: no sky to find
                                       .estimateCenter = false},
                                      nullptr, &m);
    // 4x4 visible pixels per working pixel, masked where x < 8 (the first two columns).
    EXPECT_EQ(p.visible.weights[0], 0.0);
    EXPECT_EQ(p.visible.weights[1], 0.0);
    EXPECT_EQ(p.visible.weights[2], 1.0);
    // Column 15 of the working grid averages visible x = 60..63 (values 61..64): 62.5 / peak.
    EXPECT_NEAR(p.visible.values[15] * p.visiblePeak, 62.5, 1e-3);
    // Rows of the 32-px image average in pairs (bilinear sub-samples of a linear ramp, exact away
    // from the clamped edge): working row 5 = (10.5 + 11.5)/2 = 11, times eq. 3's factor.
    EXPECT_NEAR(p.first.values[5 * 16] * p.firstPeak, radioToHalpha(11.0, 5.0),
                1e-6 * radioToHalpha(11.0, 5.0));
    EXPECT_EQ(p.overlap, 14.0 / 16.0);
}

TEST(ReconstructOutputs, VolumesMapsAndAShowThatLoads) {
    const auto pair = synthetic::syntheticPair(16, 70.0, 10.0, true);
    ReconstructionSettings s;
    s.levels = 2;
    s.maxIterations = 20;
    s.inclinationDeg = 70.0;
    s.orientationDeg = 10.0;
    const Reconstruction r =
        reconstruct(pair.first, pair.visible, pair.centerX, pair.centerY, Pipeline::Radio, s);
    const fs::path dir = tempDir("outputs");
    const std::string report =
        writeOutputs(dir, r, {.volumeResolution = 32, .parsecsPerUnit = 0.2});
    EXPECT_NE(report.find("inclination: 70 deg"), std::string::npos);
    for (const char* f : {"gas_map.exr", "dust_map.exr", "first_model.exr", "visible_model.exr",
                          "nebula.vdb", "nebula_show.yaml", "report.txt"})
        EXPECT_TRUE(fs::exists(dir / f)) << f;
    const image::Image gasMap = image::readExr(dir / "gas_map.exr");
    EXPECT_EQ(gasMap.width, r.nebula.gas.nr);
    EXPECT_EQ(gasMap.height, r.nebula.gas.nz);
    // The volume read back is the revolved map: the dust content of the grid equals the map's
    // volume integral ∫ d 2π r dr dz (k_d d per pc, in pc³), to the voxelization's accuracy.
    const volumes::Volume v = volumes::readVolume(dir / "nebula.vdb");
    ASSERT_TRUE(v.emission.has_value());
    double mapIntegral = 0.0;
    const Map& d = r.nebula.dust;
    for (int iz = 0; iz < d.nz; ++iz)
        for (int ir = 0; ir < d.nr; ++ir)
            mapIntegral +=
                d.at(ir, iz) * 2.0 * M_PI * (ir + 0.5) * d.cellR() * d.cellR() * d.cellZ();
    mapIntegral *= r.nebula.scalars.dustScale * std::pow(0.2, 2);  // per pc × pc³
    ASSERT_GT(mapIntegral, 0.0);
    // 32 voxels across the 16-cell-wide map: the nearest-cell errors of the revolved edges
    // average out to a few per cent of the content.
    EXPECT_NEAR(volumes::dustContent(v.dust), mapIntegral, 0.05 * mapIntegral);
    const timeline::Show show = timeline::Show::load(dir / "nebula_show.yaml");
    EXPECT_EQ(show.frameCount(), 360);
    const scene::SceneState first = show.evaluateFrame(0);
    EXPECT_GT(first.camera.position.z, 0.0);  // starts at the telescope's view
}

}  // namespace
}  // namespace dustdome::reconstruct
