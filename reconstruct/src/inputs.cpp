#include "dustdome/reconstruct/inputs.h"

#include "dustdome/base/error.h"
#include "dustdome/image/exr.h"
#include "dustdome/image/png.h"
#include "dustdome/volumes/grid.h"

#include <fitsio.h>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdio>
#include <limits>
#include <numbers>
#include <sstream>

namespace dustdome::reconstruct {

namespace {

constexpr double k_degree = std::numbers::pi / 180.0;

[[noreturn]] void fail(const std::filesystem::path& file, const std::string& what) {
    throw InputError({file.string(), 0, 0}, what);
}

std::string lower(std::string s) {
    std::transform(s.begin(), s.end(), s.begin(),
                   [](unsigned char c) { return char(std::tolower(c)); });
    return s;
}

std::string fitsMessage(int status) {
    char text[FLEN_STATUS] = {0};
    fits_get_errstatus(status, text);
    return text;
}

bool readKey(fitsfile* f, const char* key, double& value) {
    int status = 0;
    double v = 0.0;
    fits_read_key(f, TDOUBLE, key, &v, nullptr, &status);
    if (status != 0) return false;
    value = v;
    return true;
}

// Paper 001 section 5: images from different telescopes are aligned and scaled to each other;
// the WCS keywords (FITS standard, Greisen & Calabretta 2002) say where each pixel looks.
std::optional<LinearWcs> readWcs(fitsfile* f) {
    LinearWcs w;
    if (!readKey(f, "CRPIX1", w.crpix[0]) || !readKey(f, "CRPIX2", w.crpix[1]) ||
        !readKey(f, "CRVAL1", w.crval[0]) || !readKey(f, "CRVAL2", w.crval[1]))
        return std::nullopt;
    double cd11 = 0, cd12 = 0, cd21 = 0, cd22 = 0;
    if (readKey(f, "CD1_1", cd11) && readKey(f, "CD2_2", cd22)) {
        readKey(f, "CD1_2", cd12);
        readKey(f, "CD2_1", cd21);
    } else {
        double cdelt1 = 0, cdelt2 = 0, crota = 0;
        if (!readKey(f, "CDELT1", cdelt1) || !readKey(f, "CDELT2", cdelt2)) return std::nullopt;
        readKey(f, "CROTA2", crota);
        // The AIPS convention (Greisen & Calabretta 2002, eq. 189).
        const double c = std::cos(crota * k_degree), s = std::sin(crota * k_degree);
        cd11 = cdelt1 * c;
        cd12 = -cdelt2 * s;
        cd21 = cdelt1 * s;
        cd22 = cdelt2 * c;
    }
    w.cd[0][0] = cd11;
    w.cd[0][1] = cd12;
    w.cd[1][0] = cd21;
    w.cd[1][1] = cd22;
    if (!(std::abs(cd11 * cd22 - cd12 * cd21) > 0.0)) return std::nullopt;
    return w;
}

// Checks the size the header claims before a pixel buffer is allocated (issue 18: a header
// claiming 100000 x 100000 pixels failed with an unnamed std::bad_alloc): the data must be in the
// file (FITS standard 4.0, section 3.3.2: NAXIS1 x NAXIS2 x |BITPIX|/8 bytes from the data
// start; gzip-compressed files and tile-compressed images are decompressed by cfitsio and
// cannot be measured so) and within the memory budget (the pixels as doubles, twice: read and
// flipped).
void checkFitsSize(fitsfile* f, const std::filesystem::path& file, long width, long height) {
    const std::string dims = std::to_string(width) + "x" + std::to_string(height);
    if (width > std::numeric_limits<int>::max() || height > std::numeric_limits<int>::max())
        fail(file, "the FITS header claims " + dims + " pixels, more than 2^31 along an axis");
    int status = 0, bitpix = 0, compressed = 0;
    fits_get_img_type(f, &bitpix, &status);
    compressed = fits_is_compressed_image(f, &status);
    LONGLONG headStart = 0, dataStart = 0, dataEnd = 0;
    fits_get_hduaddrll(f, &headStart, &dataStart, &dataEnd, &status);
    if (status != 0) fail(file, "cannot read the FITS image layout: " + fitsMessage(status));
    const double pixels = double(width) * double(height);
    std::error_code ec;
    const std::uintmax_t fileBytes = std::filesystem::file_size(file, ec);
    unsigned char magic[2] = {0, 0};
    if (std::FILE* in = std::fopen(file.c_str(), "rb")) {
        if (std::fread(magic, 1, 2, in) != 2) magic[0] = 0;
        std::fclose(in);
    }
    const bool gzip = magic[0] == 0x1f && magic[1] == 0x8b;
    const double dataBytes = pixels * std::abs(bitpix) / 8.0;
    if (!ec && !gzip && !compressed && double(dataStart) + dataBytes > double(fileBytes))
        fail(file, "the FITS header claims " + dims + " pixels of " + std::to_string(bitpix) +
                       " bits (" + volumes::formatBytes(std::uint64_t(dataBytes)) +
                       "), but the file has " +
                       std::to_string(fileBytes > std::uintmax_t(dataStart)
                                          ? fileBytes - std::uintmax_t(dataStart)
                                          : 0) +
                       " bytes of data after its header");
    const volumes::MemoryBudget budget = volumes::MemoryBudget::system();
    const double needed = pixels * 2.0 * sizeof(double);
    if (needed > double(budget.bytes()))
        fail(file, "the " + dims + " FITS image needs " +
                       volumes::formatBytes(std::uint64_t(needed)) +
                       " to read, more than the memory budget of " +
                       volumes::formatBytes(budget.bytes()));
}

SkyImage readFits(const std::filesystem::path& file) {
    std::error_code ec;
    if (std::filesystem::exists(file, ec) && !std::filesystem::is_regular_file(file, ec))
        fail(file, "not a regular file");
    fitsfile* f = nullptr;
    int status = 0;
    // "[0]" would be the primary HDU only; fits_open_image moves to the first HDU with an image.
    fits_open_image(&f, file.string().c_str(), READONLY, &status);
    if (status != 0) {
        // cfitsio can fail after it has opened the file (no image in it, a bad header) and
        // leave it open; closed here, or the next open of that path reuses the stale handle
        // (LeakSanitizer, scripts/sanitize).
        int closeStatus = 0;
        if (f) fits_close_file(f, &closeStatus);
        fail(file, "cannot read the FITS image: " + fitsMessage(status));
    }
    struct Closer {
        fitsfile* f;
        ~Closer() {
            int s = 0;
            fits_close_file(f, &s);
        }
    } closer{f};
    int naxis = 0;
    long naxes[8] = {0};
    fits_get_img_dim(f, &naxis, &status);
    if (status == 0 && (naxis < 2 || naxis > 8))
        fail(file, "the FITS image has " + std::to_string(naxis) + " axes; a 2D image is needed");
    fits_get_img_size(f, 8, naxes, &status);
    if (status != 0) fail(file, "cannot read the FITS image size: " + fitsMessage(status));
    for (int a = 2; a < naxis; ++a)
        if (naxes[a] != 1)
            fail(file, "the FITS image is " + std::to_string(naxis) + "D with axis " +
                           std::to_string(a + 1) + " of length " + std::to_string(naxes[a]) +
                           "; a 2D image (or one plane) is needed");
    if (naxes[0] <= 0 || naxes[1] <= 0) fail(file, "the FITS image has no pixels");
    checkFitsSize(f, file, naxes[0], naxes[1]);
    SkyImage img;
    img.file = file;
    img.width = int(naxes[0]);
    img.height = int(naxes[1]);
    std::vector<double> raw(std::size_t(img.width) * std::size_t(img.height));
    long first[8] = {1, 1, 1, 1, 1, 1, 1, 1};
    double nan = std::numeric_limits<double>::quiet_NaN();
    int anyNull = 0;
    // BSCALE/BZERO are applied by cfitsio; BLANK pixels become NaN and are reported below.
    fits_read_pix(f, TDOUBLE, first, long(raw.size()), &nan, raw.data(), &anyNull, &status);
    if (status != 0) fail(file, "cannot read the FITS pixels: " + fitsMessage(status));
    img.values.resize(raw.size());
    for (int y = 0; y < img.height; ++y)  // FITS row 1 is the bottom; ours is the top
        std::copy_n(
            raw.begin() + std::ptrdiff_t(std::size_t(img.height - 1 - y) * std::size_t(img.width)),
            img.width,
            img.values.begin() + std::ptrdiff_t(std::size_t(y) * std::size_t(img.width)));
    img.wcs = readWcs(f);
    return img;
}

SkyImage fromImage(const std::filesystem::path& file, const image::Image& in) {
    SkyImage img;
    img.file = file;
    img.width = in.width;
    img.height = in.height;
    if (in.width <= 0 || in.height <= 0 || in.channelCount() == 0)
        fail(file, "the image has no pixels");
    std::vector<std::size_t> use;
    if (auto y = in.channelIndex("Y")) {
        use = {*y};
    } else if (auto r = in.channelIndex("R"), g = in.channelIndex("G"), b = in.channelIndex("B");
               r && g && b) {
        use = {*r, *g, *b};
    } else {
        use = {0};
    }
    img.values.resize(std::size_t(in.width) * std::size_t(in.height));
    for (int y = 0; y < in.height; ++y)
        for (int x = 0; x < in.width; ++x) {
            double s = 0.0;
            for (std::size_t c : use) s += double(in.at(x, y, c));
            img.values[std::size_t(y) * std::size_t(in.width) + std::size_t(x)] =
                s / double(use.size());
        }
    return img;
}

SkyImage readAny(const std::filesystem::path& file) {
    const std::string ext = lower(file.extension().string());
    if (ext == ".fits" || ext == ".fit" || ext == ".fts") return readFits(file);
    try {
        if (ext == ".exr") return fromImage(file, image::readExr(file));
        if (ext == ".png") return fromImage(file, image::readPng(file));
    } catch (const InputError&) {
        throw;
    } catch (const Error& e) {
        fail(file, e.what());
    }
    fail(file, "unknown image format '" + ext + "' (FITS .fits/.fit/.fts, .exr or .png)");
}

void checkFinite(const SkyImage& img) {
    std::size_t bad = 0, first = 0;
    for (std::size_t i = 0; i < img.values.size(); ++i)
        if (!std::isfinite(img.values[i]) && bad++ == 0) first = i;
    if (bad > 0) {
        std::ostringstream s;
        s << bad << " pixels are NaN or infinite, the first at pixel ("
          << first % std::size_t(img.width) << ", " << first / std::size_t(img.width)
          << ") (x right, y down from the top left); mask or fill them before reconstructing";
        fail(img.file, s.str());
    }
}

double sampleBilinear(const SkyImage& img, double u, double v, bool& inside) {
    // u, v continuous (pixel centres at i + 0.5), top-left origin; zero outside.
    inside = u >= 0.0 && v >= 0.0 && u <= img.width && v <= img.height;
    if (!inside) return 0.0;
    const double fx = std::clamp(u - 0.5, 0.0, img.width - 1.0);
    const double fy = std::clamp(v - 0.5, 0.0, img.height - 1.0);
    const int x0 = int(fx), y0 = int(fy);
    const int x1 = std::min(x0 + 1, img.width - 1), y1 = std::min(y0 + 1, img.height - 1);
    const double wx = fx - x0, wy = fy - y0;
    const auto at = [&](int x, int y) {
        return img.values[std::size_t(y) * std::size_t(img.width) + std::size_t(x)];
    };
    return (1 - wy) * ((1 - wx) * at(x0, y0) + wx * at(x1, y0)) +
           wy * ((1 - wx) * at(x0, y1) + wx * at(x1, y1));
}

}  // namespace

void LinearWcs::toSky(double i, double j, double& ra, double& dec) const {
    const double di = i - crpix[0], dj = j - crpix[1];
    const double x = cd[0][0] * di + cd[0][1] * dj, y = cd[1][0] * di + cd[1][1] * dj;
    dec = crval[1] + y;
    ra = crval[0] + x / std::cos(crval[1] * k_degree);
}

void LinearWcs::toPixel(double ra, double dec, double& i, double& j) const {
    double dra = ra - crval[0];
    while (dra > 180.0) dra -= 360.0;
    while (dra < -180.0) dra += 360.0;
    const double x = dra * std::cos(crval[1] * k_degree), y = dec - crval[1];
    const double det = cd[0][0] * cd[1][1] - cd[0][1] * cd[1][0];
    i = crpix[0] + (cd[1][1] * x - cd[0][1] * y) / det;
    j = crpix[1] + (-cd[1][0] * x + cd[0][0] * y) / det;
}

double LinearWcs::pixelScaleDeg() const {
    return std::sqrt(std::abs(cd[0][0] * cd[1][1] - cd[0][1] * cd[1][0]));
}

SkyImage readSkyImage(const std::filesystem::path& file) {
    SkyImage img = readAny(file);
    checkFinite(img);
    if (std::none_of(img.values.begin(), img.values.end(), [](double v) { return v > 0.0; }))
        fail(file, "the image is empty (no pixel above zero)");
    return img;
}

SkyImage readMask(const std::filesystem::path& file) {
    SkyImage img = readAny(file);
    checkFinite(img);
    return img;
}

AlignedPair alignImages(const SkyImage& first, const SkyImage& visible,
                        const AlignmentOptions& options, const SkyImage* firstMask,
                        const SkyImage* visibleMask, const SkyImage* backgroundMask) {
    if (options.size < 4)
        throw Error("reconstruct: the working grid must be at least 4 pixels (--size)");
    for (const auto& [mask, img] : {std::pair{firstMask, &first}, std::pair{visibleMask, &visible}})
        if (mask && (mask->width != img->width || mask->height != img->height))
            fail(mask->file, "the mask is " + std::to_string(mask->width) + "x" +
                                 std::to_string(mask->height) + " but its image " +
                                 img->file.string() + " is " + std::to_string(img->width) + "x" +
                                 std::to_string(img->height));
    const int n = options.size;
    const bool sky = first.wcs && visible.wcs;
    // The working grid: the visible image's larger side, centred (continuous visible pixels).
    const double side = std::max(visible.width, visible.height);
    const double scaleVis = side / n;  // visible pixels per working pixel
    const double ox = 0.5 * (visible.width - side), oy = 0.5 * (visible.height - side);
    // Where a point of the visible image (continuous, top-left origin) lies in the first image.
    const auto toFirst = [&](double u, double v, double& fu, double& fv) {
        if (sky) {
            double ra, dec, i, j;
            visible.wcs->toSky(u + 0.5, visible.height - v + 0.5, ra, dec);
            first.wcs->toPixel(ra, dec, i, j);
            fu = i - 0.5;
            fv = first.height - j + 0.5;
        } else {
            fu = u / visible.width * first.width;
            fv = v / visible.height * first.height;
        }
    };
    // Supersampling: enough sub-samples that every source pixel under a working pixel is seen.
    double firstPerWorking = scaleVis;
    if (sky)
        firstPerWorking = scaleVis * visible.wcs->pixelScaleDeg() / first.wcs->pixelScaleDeg();
    else
        firstPerWorking = scaleVis * first.width / visible.width;
    const int sub = std::clamp(int(std::ceil(std::max(scaleVis, firstPerWorking))), 1, 16);

    AlignedPair out;
    out.first = {n, n, std::vector<double>(std::size_t(n) * n, 0.0),
                 std::vector<double>(std::size_t(n) * n, 0.0)};
    out.visible = out.first;
    out.centerX = out.centerY = n / 2.0;
    if (backgroundMask &&
        (backgroundMask->width != visible.width || backgroundMask->height != visible.height))
        fail(backgroundMask->file,
             "the background mask is " + std::to_string(backgroundMask->width) + "x" +
                 std::to_string(backgroundMask->height) + " but the visible image " +
                 visible.file.string() + " is " + std::to_string(visible.width) + "x" +
                 std::to_string(visible.height));
    std::vector<double> background;  // on the working grid: 1 where all sub-samples are sky
    if (backgroundMask) background.assign(std::size_t(n) * n, 0.0);
    std::size_t both = 0;
    for (int y = 0; y < n; ++y)
        for (int x = 0; x < n; ++x) {
            double sf = 0, sv = 0, wf = 0, wv = 0;
            for (int sy = 0; sy < sub; ++sy)
                for (int sx = 0; sx < sub; ++sx) {
                    const double u = ox + (x + (sx + 0.5) / sub) * scaleVis;
                    const double v = oy + (y + (sy + 0.5) / sub) * scaleVis;
                    bool in = false;
                    const double a = sampleBilinear(visible, u, v, in);
                    if (backgroundMask) {
                        bool bin = false;
                        const double bm = sampleBilinear(*backgroundMask, u, v, bin);
                        background[std::size_t(y) * std::size_t(n) + std::size_t(x)] +=
                            bin && bm > 0.5 ? 1.0 / (double(sub) * sub) : 0.0;
                    }
                    double m = in ? 1.0 : 0.0;
                    if (in && visibleMask)
                        m = sampleBilinear(*visibleMask, u, v, in) > 0.5 ? 1.0 : 0.0;
                    sv += m * a;
                    wv += m;
                    double fu, fv;
                    toFirst(u, v, fu, fv);
                    const double b = sampleBilinear(first, fu, fv, in);
                    m = in ? 1.0 : 0.0;
                    if (in && firstMask)
                        m = sampleBilinear(*firstMask, fu, fv, in) > 0.5 ? 1.0 : 0.0;
                    sf += m * b;
                    wf += m;
                }
            const std::size_t i = std::size_t(y) * std::size_t(n) + std::size_t(x);
            const double s2 = double(sub) * sub;
            out.visible.values[i] = wv > 0 ? sv / wv : 0.0;
            out.visible.weights[i] = wv / s2;
            out.first.values[i] = wf > 0 ? sf / wf : 0.0;
            out.first.weights[i] = wf / s2;
            if (wv > 0 && wf > 0) ++both;
        }
    out.overlap = double(both) / (double(n) * n);
    if (both == 0)
        fail(first.file, "the image does not overlap " + visible.file.string() +
                             (sky ? " on the sky (their WCS place them apart)" : ""));
    if (options.radioFrequencyGHz)
        for (double& v : out.first.values) v = radioToHalpha(v, *options.radioFrequencyGHz);
    if (backgroundMask)
        for (double& b : background) b = b > 0.999 ? 1.0 : 0.0;
    for (auto* img : {&out.first, &out.visible}) {
        BackgroundEstimate bg = estimateBackground(*img, backgroundMask ? &background : nullptr);
        if (options.subtractBackground)
            for (double& v : img->values) v -= bg.level;
        (img == &out.first ? out.firstBackground : out.visibleBackground) = bg;
        double peak = 0.0;
        for (std::size_t i = 0; i < img->values.size(); ++i)
            if (img->weights[i] > 0.0) peak = std::max(peak, img->values[i]);
        const std::filesystem::path& file = img == &out.first ? first.file : visible.file;
        if (!(peak > 0.0))
            fail(file, "the image is empty where it is used (no unmasked pixel above zero)");
        for (double& v : img->values) v /= peak;
        (img == &out.first ? out.firstPeak : out.visiblePeak) = peak;
        BackgroundEstimate& b = img == &out.first ? out.firstBackground : out.visibleBackground;
        b.level /= peak;
        b.sigma /= peak;
    }
    if (options.estimateCenter) {
        BackgroundEstimate b = out.firstBackground;
        if (options.subtractBackground) b.level = 0.0;
        try {
            estimateCenter(out.first, b, out.centerX, out.centerY);
        } catch (const Error&) {
            fail(first.file, "no pixel stands 3 sigma above the background (" +
                                 std::to_string(b.level) + " +- " + std::to_string(b.sigma) +
                                 " of the peak) to find the star; place it at the grid's centre "
                                 "instead (--grid-center)");
        }
    }
    if (visible.wcs) out.pixelScaleArcsec = visible.wcs->pixelScaleDeg() * 3600.0 * scaleVis;
    return out;
}

}  // namespace dustdome::reconstruct
