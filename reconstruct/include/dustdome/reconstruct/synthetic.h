#pragma once
// A known axisymmetric nebula for the reconstruction tests and `dustdome bench reconstruct`:
// bipolar gas lobes on a shell and an equatorial dust torus (the structure paper 001 section 2
// describes), rendered by the forward model from finer maps than the reconstruction uses.
#include "dustdome/reconstruct/forward_model.h"
#include "dustdome/reconstruct/optimizer.h"

#include <cmath>
#include <random>

namespace dustdome::reconstruct::synthetic {

inline double truthGas(double r, double z) {
    const double rho = std::hypot(r, z);
    const double lobes = 0.3 + 0.7 * z * z / (rho * rho + 1e-9);
    return std::exp(-std::pow((rho - 0.5) / 0.15, 2)) * lobes;
}
inline double truthDust(double r, double z) {
    const double rho = std::hypot(r, z);
    return 1.2 * std::exp(-std::pow((rho - 0.4) / 0.12, 2)) * std::exp(-std::pow(z / 0.2, 2));
}

inline Map sampledMap(int nr, int nz, double (*f)(double, double)) {
    Map m(nr, nz, 1.0, 1.0);
    for (int iz = 0; iz < nz; ++iz)
        for (int ir = 0; ir < nr; ++ir)
            m.at(ir, iz) = f((ir + 0.5) * m.cellR(), -1.0 + (iz + 0.5) * m.cellZ());
    return m;
}

inline Nebula truthNebula(int nr = 128, int nz = 256) {
    Nebula n;
    n.gas = sampledMap(nr, nz, truthGas);
    n.dust = sampledMap(nr, nz, truthDust);
    n.scalars = {.emissionScale = 1.0, .dustScale = 1.0, .starLuminosity = 30.0};
    return n;
}

// The two images of the truth at `size` pixels, each normalized to a peak of 1, with Gaussian
// noise of standard deviation `noise` (of the peak) added.
struct SyntheticPair {
    ObservedImage first, visible;
    double centerX = 0.0, centerY = 0.0;
};

inline ObservedImage normalized(std::vector<double> v, int size, double noise, std::mt19937& rng) {
    double peak = 0.0;
    for (double x : v) peak = std::max(peak, x);
    std::normal_distribution<double> n(0.0, noise);
    for (double& x : v) x = x / peak + (noise > 0.0 ? n(rng) : 0.0);
    return {size, size, std::move(v), {}};
}

// radio: the first image is the gas' emission (U'); otherwise the dust's (I). The star (the
// nebula's centre) at the grid's centre shifted by (shiftX, shiftY) pixels.
inline SyntheticPair syntheticPair(int size, double inclination, double orientation, bool radio,
                                   double noise = 0.0, unsigned seed = 1, double shiftX = 0.0,
                                   double shiftY = 0.0) {
    const Nebula truth = truthNebula();
    const ImageGeometry geo{.width = size,
                            .height = size,
                            .pixelSize = 2.0 / size,
                            .centerX = size / 2.0 + shiftX,
                            .centerY = size / 2.0 + shiftY,
                            .inclinationDeg = inclination,
                            .orientationDeg = orientation};
    Nebula emissive;
    emissive.gas = radio ? truth.gas : truth.dust;
    std::mt19937 rng(seed);
    SyntheticPair p;
    p.first = normalized(renderImage(emissive, geo, ModelTerms::EmissionOnly), size, noise, rng);
    p.visible = normalized(renderImage(truth, geo, ModelTerms::Full), size, noise, rng);
    p.centerX = geo.centerX;
    p.centerY = geo.centerY;
    return p;
}

// The relative L2 difference of two maps over the region where the truth is significant,
// after scaling `m` by the best factor (the maps are recovered up to scale, paper 001 section 3).
inline double mapError(const Map& m, double (*truth)(double, double)) {
    double mt = 0.0, tt = 0.0, mm = 0.0;
    for (int iz = 0; iz < m.nz; ++iz)
        for (int ir = 0; ir < m.nr; ++ir) {
            const double r = (ir + 0.5) * m.cellR(), z = -1.0 + (iz + 0.5) * m.cellZ();
            const double t = truth(r, z), v = m.at(ir, iz);
            const double w = r;  // volume weight of the revolved cell
            mt += w * v * t;
            tt += w * t * t;
            mm += w * v * v;
        }
    const double s = mm > 0.0 ? mt / mm : 0.0;
    return std::sqrt(std::max(0.0, tt - 2.0 * s * mt + s * s * mm) / tt);
}

}  // namespace dustdome::reconstruct::synthetic
