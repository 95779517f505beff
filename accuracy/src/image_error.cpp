// The fast image's error against the reference, and how far that error can move with the
// reference's own Monte-Carlo noise (docs/accuracy.md "The gate": the derivation).
#include "dustdome/accuracy/report.h"

#include "dustdome/base/error.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <string>

namespace dustdome::accuracy {

namespace {

// Three-channel copy of an image's first three channels, each value times `gain`.
image::Image scaledRgb(const image::Image& in, float gain) {
    image::Image out(in.width, in.height, {"R", "G", "B"});
    const std::size_t n = std::size_t(in.width) * std::size_t(in.height),
                      stride = in.channelCount();
    for (std::size_t p = 0; p < n; ++p)
        for (std::size_t c = 0; c < 3; ++c)
            out.pixels[p * 3 + c] = gain * in.pixels[p * stride + c];
    return out;
}

double relativeRms(const std::vector<float>& a, const std::vector<float>& b) {
    double num = 0.0, den = 0.0;
    for (std::size_t i = 0; i < a.size(); ++i) {
        num += double(a[i] - b[i]) * double(a[i] - b[i]);
        den += double(b[i]) * double(b[i]);
    }
    return den > 0 ? std::sqrt(num / den) : 0.0;
}

// The derivative of E = sqrt(Σ(f − r)² / Σ r²) with respect to one reference value r_p
// (first-order delta method, docs/accuracy.md "The gate"):
//     ∂E/∂r_p = −[(f_p − r_p) + E² r_p] / (E · Σ r²).
double errorSlope(double f, double r, double e, double den) {
    return -((f - r) + e * e * r) / (e * den);
}

}  // namespace

double referenceNoise(const ReferenceImage& ref, std::size_t c) {
    double noise = 0.0, den = 0.0;
    const std::size_t n = std::size_t(ref.radiance.width) * std::size_t(ref.radiance.height);
    for (std::size_t p = 0; p < n; ++p) {
        const double rv = ref.radiance.pixels[p * 3 + c], sv = ref.standardError.pixels[p * 3 + c];
        noise += sv * sv;
        den += rv * rv;
    }
    return den > 0 ? std::sqrt(noise / den) : 0.0;
}

ImageError compareToReference(const image::Image& fast, const ReferenceImage& ref,
                              const color::DisplayTransform& display) {
    if (fast.width != ref.radiance.width || fast.height != ref.radiance.height ||
        fast.channelCount() < 3)
        throw Error("accuracy: the fast image is " + std::to_string(fast.width) + "x" +
                    std::to_string(fast.height) + ", the reference " +
                    std::to_string(ref.radiance.width) + "x" + std::to_string(ref.radiance.height));
    ImageError e;
    const std::size_t n = std::size_t(fast.width) * std::size_t(fast.height),
                      stride = fast.channelCount();
    const std::vector<float>& r = ref.radiance.pixels;
    const std::vector<float>& s = ref.standardError.pixels;
    double num[3] = {}, den[3] = {}, sumG = 0.0;
    for (std::size_t p = 0; p < n; ++p)
        for (std::size_t c = 0; c < 3; ++c) {
            const double f = fast.pixels[p * stride + c], rv = r[p * 3 + c];
            num[c] += (f - rv) * (f - rv);
            den[c] += rv * rv;
            if (c == 1) sumG += rv;
        }
    for (std::size_t c = 0; c < 3; ++c) {
        e.channel[c] = den[c] > 0 ? std::sqrt(num[c] / den[c]) : 0.0;
        e.noise[c] = referenceNoise(ref, c);
        // Var(E) ≈ Σ_p (∂E/∂r_p)² σ_p²: the pixels and channels of the reference are independent
        // estimates (a random stream each, path_tracer.h). At E = 0 the slope is undefined; the
        // noise itself, sqrt(Σσ²/Σr²), is then the scale of E under another seed.
        if (!(e.channel[c] > 0.0)) {
            e.channelSd[c] = e.noise[c];
            continue;
        }
        double var = 0.0;
        for (std::size_t p = 0; p < n; ++p) {
            const double slope =
                errorSlope(fast.pixels[p * stride + c], r[p * 3 + c], e.channel[c], den[c]);
            var += slope * slope * double(s[p * 3 + c]) * double(s[p * 3 + c]);
        }
        e.channelSd[c] = std::sqrt(var);
    }

    // Display: the same exposure for both, chosen from the reference (mean V radiance → 0.18).
    const double meanG = sumG / double(n);
    const double gain = meanG > 0 ? 0.18 / meanG : 1.0;
    auto displayed = [&](const image::Image& linear, double g) {
        image::Image img = scaledRgb(linear, float(g));
        display.apply(img);
        return img;
    };
    const image::Image x = displayed(fast, gain), y = displayed(ref.radiance, gain);
    e.display = relativeRms(x.pixels, y.pixels);
    if (!(e.display > 0.0)) {
        e.displaySd = e.noise[1];
        return e;
    }

    // The display error's spread, by the same delta method through the display transform g:
    // ∂E_d/∂r_{p,c} = Σ_k ∂E_d/∂y_{p,k} · ∂y_{p,k}/∂r_{p,c}, plus for c = V the path through the
    // exposure gain (the gain is 0.18 / mean V of the reference). ∂y/∂r is the secant of g over
    // the reference's ±1σ (g is a tone curve with a matrix: a secant over the noise's own scale
    // is what the noise sees), one input channel at a time (the channels' noises are independent).
    double dd = 0.0;
    for (float v : y.pixels) dd += double(v) * double(v);
    std::vector<double> varParts(n * 3, 0.0);  // the slope of E_d in r_{p,c}, times σ_{p,c}
    for (std::size_t c = 0; c < 3; ++c) {
        image::Image up = ref.radiance, down = ref.radiance;
        for (std::size_t p = 0; p < n; ++p) {
            up.pixels[p * 3 + c] = r[p * 3 + c] + s[p * 3 + c];
            down.pixels[p * 3 + c] = std::max(0.0f, r[p * 3 + c] - s[p * 3 + c]);
        }
        const image::Image yu = displayed(up, gain), yd = displayed(down, gain);
        for (std::size_t p = 0; p < n; ++p) {
            const double span = double(up.pixels[p * 3 + c]) - double(down.pixels[p * 3 + c]);
            if (!(span > 0.0)) continue;
            double d = 0.0;
            for (std::size_t k = 0; k < 3; ++k) {
                const std::size_t i = p * 3 + k;
                const double dy =
                    (double(yu.pixels[i]) - double(yd.pixels[i])) * double(s[p * 3 + c]) / span;
                d += errorSlope(x.pixels[i], y.pixels[i], e.display, dd) * dy;
            }
            varParts[p * 3 + c] += d;
        }
    }
    // The gain path: dE_d/d(gain) by a central difference, times ∂gain/∂r_{p,V} = −gain / Σ r_V.
    constexpr double h = 1e-3;
    const double ePlus = relativeRms(displayed(fast, gain * (1 + h)).pixels,
                                     displayed(ref.radiance, gain * (1 + h)).pixels);
    const double eMinus = relativeRms(displayed(fast, gain * (1 - h)).pixels,
                                      displayed(ref.radiance, gain * (1 - h)).pixels);
    const double dEdGain = (ePlus - eMinus) / (2 * h * gain);
    if (sumG > 0)
        for (std::size_t p = 0; p < n; ++p)
            varParts[p * 3 + 1] += dEdGain * (-gain / sumG) * double(s[p * 3 + 1]);
    double var = 0.0;
    for (double v : varParts) var += v * v;
    e.displaySd = std::sqrt(var);
    return e;
}

}  // namespace dustdome::accuracy
