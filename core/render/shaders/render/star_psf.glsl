// The stars' point-spread function, a function of the angle θ between a pixel's direction and the
// star's (docs/rendering.md "Stars"), written once for the CPU (star_image.cpp, in double) and any
// GPU drawing of point sources (issue 23's sky) in float. Angles are in radians.
//
//     P(θ) = (1 − h) · G(θ) / ∫G dΩ  +  h · H(θ) / ∫H dΩ
//     G(θ) = exp(−θ² / 2σ²),  σ² = σ_core² + (k_pixel · Δ)²
//     H(θ) = (1 + θ²/α²)^(−β) · (1 − θ²/θ_max²)²  for θ < θ_max, else 0
//
// G is the star's image proper: a Gaussian core of angular width σ_core, widened by the display's
// pixel (Δ = √Ω of the pixel at the star, k_pixel of it: a Gaussian stand-in for the pixel's
// reconstruction filter, so that a star smaller than a pixel is not point-sampled and does not
// twinkle as it drifts). H is the glare of the optics and the eye: a Moffat profile (Moffat 1969,
// A&A 3, 455) whose θ^(−2β) = θ^(−2.5) wing lies between the 10/θ³ and 5/θ² terms of the CIE
// disability-glare spread function (CIE 135/1-1999, Vos & van den Berg), windowed to zero at
// θ_max by a smooth taper so that no edge shows however bright the star. h is the fraction of the flux in the
// glare. The profile is fixed in angle; a brighter star's glare stays above the display's black
// (and its core above white) out to a larger angle, which is how real optics look. Each part is
// normalized by its discrete sum over the pixels it lands on (star_image.h), so a frame's pixels
// carry exactly the star's flux at any size and sub-pixel position.
#ifndef DUSTDOME_RENDER_STAR_PSF
#define DUSTDOME_RENDER_STAR_PSF
#include "common/shared.glsl"

DD_CONST k_starCoreSigma = 4.363323129985824e-4;   // σ_core: 1.5 arcmin
DD_CONST k_starPixelFilter = 0.5;                  // k_pixel: σ of the pixel filter, in pixels
DD_CONST k_starHaloFraction = 0.08;                // h
DD_CONST k_starHaloAlpha = 0.0029088820866572155;  // α: 10 arcmin
DD_CONST k_starHaloBeta = 1.25;                    // β
DD_CONST k_starHaloRadius = 0.069813170079773182;  // θ_max: 4 degrees

// σ of the core for a display pixel of angular size pixelAngle (√Ω).
DD_FUNC DD_REAL starCoreSigma(DD_REAL pixelAngle) {
    DD_REAL p = k_starPixelFilter * pixelAngle;
    return sqrt(k_starCoreSigma * k_starCoreSigma + p * p);
}

// G(θ), unnormalized (1 at the centre).
DD_FUNC DD_REAL starCoreShape(DD_REAL theta, DD_REAL sigma) {
    DD_REAL x = theta / sigma;
    return exp(-0.5 * x * x);
}

// H(θ), unnormalized (1 at the centre).
DD_FUNC DD_REAL starHaloShape(DD_REAL theta) {
    if (theta >= k_starHaloRadius) return 0.0;
    DD_REAL x = theta / k_starHaloAlpha;
    DD_REAL w = 1.0 - (theta / k_starHaloRadius) * (theta / k_starHaloRadius);
    // (1 + x²)^(−β) with β = k_starHaloBeta = 5/4: 1 / (q · q^(1/4)), two square roots where pow
    // costs a log and an exp (the CPU evaluates it per pixel of every glare; render_tests'
    // StarImage.TheProfileIsTheDocumentedFunctionOfAngle checks it against pow(q, −β)).
    DD_REAL q = 1.0 + x * x;
    return w * w / (q * sqrt(sqrt(q)));
}

// The angle between two unit vectors a chord c = |a − b| apart, θ = 2 asin(c / 2), accurate at
// small angles. Below c = 0.1 (5.7°: every sky star's footprint, and the whole 4° glare) by its
// Taylor series, 2 asin(c/2) = c + c³/24 + 3c⁵/640 + 5c⁷/7168 + ... (Abramowitz & Stegun 4.4.40),
// whose next term is 1.2e-4 c⁸ ≤ 1.2e-12 of θ there; asin beyond (acos of the dot product would
// lose half the digits at small angles).
DD_FUNC DD_REAL starAngleFromChord(DD_REAL c) {
    if (c >= 0.1) return 2.0 * asin(min(1.0, 0.5 * c));
    DD_REAL c2 = c * c;
    return c * (1.0 + c2 * (1.0 / 24.0 + c2 * (3.0 / 640.0 + c2 * (5.0 / 7168.0))));
}

// The weights (x: the core's, y: the glare's) that make a point's radiance
//     L = F · (x G + y H)
// carry its flux F over its footprint (star_image.h): coreSum = ΣGΩ and haloSum = ΣHΩ are the
// shapes' sums weighted by solid angle over the footprint's pixels, tail = T = C(θ_max) − C(θ_h)
// the glare's integral beyond its cut (0 for the whole glare). The glare keeps its radiance
// h F H / ∫H dΩ where drawn, y = h / (ΣHΩ + T), and the core takes the rest,
// x = (1 − h ΣHΩ / (ΣHΩ + T)) / ΣGΩ: Σ L Ω = F by construction. With glareCap > 0 (the glare's
// level at most glareCap F at its centre, H(0) = 1: k_glarePeakOverCeiling M / F, star_image.h)
// the flux taken off the glare goes into the core. (0, 0) where a sum is empty: nothing drawn.
DD_FUNC DD_VEC2 starPartWeights(DD_REAL coreSum, DD_REAL haloSum, DD_REAL tail, DD_REAL glareCap) {
    DD_REAL all = haloSum + tail;
    if (!(coreSum > 0.0) || !(all > 0.0)) return DD_VEC2(0.0, 0.0);
    DD_REAL haloWeight = k_starHaloFraction / all;
    DD_REAL coreWeight = (1.0 - k_starHaloFraction * haloSum / all) / coreSum;
    if (glareCap > 0.0 && haloWeight > glareCap) {
        coreWeight += (haloWeight - glareCap) * haloSum / coreSum;
        haloWeight = glareCap;
    }
    return DD_VEC2(coreWeight, haloWeight);
}

// The glare ceiling's shoulder as a factor on the linear glare L (its brightest channel):
// M (1 − e^(−L/M)) / L = (1 − e^(−x)) / x with x = L / M (star_image.h, PointFootprint), 1
// where L ≤ 1e-6 M. Below x = 0.1 by its series 1 − x/2 + x²/6 − x³/24 + x⁴/120 (the
// exponential's, Abramowitz & Stegun 4.2.1; the next term, x⁵/720, is below 1.4e-8 there), where
// 1 − e^(−x) in float would lose the digits of a small x.
DD_FUNC DD_REAL starGlareShoulder(DD_REAL L, DD_REAL M) {
    if (!(L > 1e-6 * M)) return 1.0;
    DD_REAL x = L / M;
    if (x < 0.1) return 1.0 - x * (0.5 - x * (1.0 / 6.0 - x * (1.0 / 24.0 - x / 120.0)));
    return (1.0 - exp(-x)) / x;
}
#endif
