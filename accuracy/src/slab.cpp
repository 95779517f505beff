#include "dustdome/accuracy/slab.h"

#include "dustdome/base/error.h"
#include "dustdome/base/format.h"
#include "transport.h"

#include <tbb/parallel_for.h>

#include <chrono>
#include <cmath>
#include <vector>

namespace dustdome::accuracy {

void SlabProblem::validate() const {
    if (!(opticalDepth > 0.0) || !std::isfinite(opticalDepth))
        throw Error("slab: opticalDepth must be finite and > 0 (got " + shortNumber(opticalDepth) + ")");
    if (!(albedo >= 0.0 && albedo <= 1.0))
        throw Error("slab: albedo must be in [0, 1] (got " + shortNumber(albedo) + ")");
    if (!phase) throw Error("slab: no phase function");
    if (!(mu0 > 0.0 && mu0 <= 1.0)) throw Error("slab: mu0 must be in (0, 1] (got " + shortNumber(mu0) + ")");
    if (!(majorantFactor >= 1.0) || !std::isfinite(majorantFactor))
        throw Error("slab: majorantFactor must be finite and >= 1 (got " + shortNumber(majorantFactor) + ")");
}

namespace {

// The slab 0 ≤ z ≤ τ in units of the extinction length (σ_ext = 1), unbounded in x and y.
struct SlabMedium {
    double tau, sigmaMajorant;
    bool clip(const glm::dvec3& o, const glm::dvec3& d, double& t0, double& t1) const {
        t0 = 0.0;
        if (d.z > 0.0)
            t1 = (tau - o.z) / d.z;
        else if (d.z < 0.0)
            t1 = -o.z / d.z;
        else
            t1 = std::numeric_limits<double>::infinity();
        return t1 > 0.0;
    }
    double majorant() const { return sigmaMajorant; }
    double sigmaExt(const glm::dvec3&) const { return 1.0; }
};

struct Tally {
    double r = 0, r2 = 0, td = 0, td2 = 0, tu = 0;
};

}  // namespace

SlabResult simulateSlab(const SlabProblem& p, std::uint64_t photons, std::uint64_t seed) {
    p.validate();
    const auto start = std::chrono::steady_clock::now();
    const std::uint64_t blocks = std::max<std::uint64_t>(1, (photons + k_slabPhotonsPerBlock - 1) / k_slabPhotonsPerBlock);
    const SlabMedium medium{p.opticalDepth, p.majorantFactor};
    std::vector<Tally> tallies(blocks);
    tbb::parallel_for(std::uint64_t(0), blocks, [&](std::uint64_t block) {
        detail::Rng rng(seed, block);
        Tally t;
        for (std::uint64_t n = 0; n < k_slabPhotonsPerBlock; ++n) {
            glm::dvec3 x{0.0}, d{std::sqrt(1.0 - p.mu0 * p.mu0), 0.0, p.mu0};
            double w = 1.0;
            bool scattered = false;
            for (;;) {
                double t0, t1;
                medium.clip(x, d, t0, t1);
                const double s = detail::deltaTrack(medium, x, d, t0, t1, rng, [](const glm::dvec3&) {});
                if (!std::isfinite(s)) break;  // leaves the slab: tallied below by its direction
                x += s * d;
                w *= p.albedo;  // σ_sct/σ_ext at a real collision (DESIGN.md: weight × a)
                scattered = true;
                if (!detail::roulette(w, rng)) {
                    w = 0.0;
                    break;
                }
                d = detail::rotateDirection(d, p.phase->sampleMu(rng.uniform()), rng.uniform());
            }
            if (w > 0.0) {
                if (d.z < 0.0) {
                    t.r += w;
                    t.r2 += w * w;
                } else if (scattered) {
                    t.td += w;
                    t.td2 += w * w;
                } else {
                    t.tu += w;
                }
            }
        }
        tallies[block] = t;
    });
    Tally sum;  // in block order: deterministic
    for (const Tally& t : tallies) {
        sum.r += t.r, sum.r2 += t.r2, sum.td += t.td, sum.td2 += t.td2, sum.tu += t.tu;
    }
    const double n = double(blocks * k_slabPhotonsPerBlock);
    auto se = [n](double s, double s2) {
        const double mean = s / n;
        return std::sqrt(std::max(0.0, s2 / n - mean * mean) / (n - 1.0));
    };
    SlabResult out;
    out.photons = blocks * k_slabPhotonsPerBlock;
    out.reflected = sum.r / n;
    out.reflectedError = se(sum.r, sum.r2);
    out.transmittedDiffuse = sum.td / n;
    out.transmittedDiffuseError = se(sum.td, sum.td2);
    out.transmittedDirect = sum.tu / n;
    out.absorbed = 1.0 - out.reflected - out.transmittedDiffuse - out.transmittedDirect;
    out.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    return out;
}

}  // namespace dustdome::accuracy
