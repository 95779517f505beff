#include "dustdome/accuracy/sphere.h"

#include "dustdome/base/error.h"
#include "dustdome/base/format.h"
#include "transport.h"

#include <tbb/parallel_for.h>

#include <cmath>
#include <vector>

namespace dustdome::accuracy {

void SphereProblem::validate() const {
    if (!(opticalDepth > 0.0) || !std::isfinite(opticalDepth))
        throw Error("sphere: opticalDepth must be finite and > 0 (got " + shortNumber(opticalDepth) + ")");
    if (!(albedo >= 0.0 && albedo <= 1.0))
        throw Error("sphere: albedo must be in [0, 1] (got " + shortNumber(albedo) + ")");
    if (!phase) throw Error("sphere: no phase function");
}

namespace {

// The unit sphere in units of its radius, σ_ext = τ; delta tracking against 1.5 τ so that null
// collisions are exercised too (as the slab).
struct SphereMedium {
    double tau;
    bool clip(const glm::dvec3& o, const glm::dvec3& d, double& t0, double& t1) const {
        // |o + t d| = 1 from inside: t = −b + √(b² − c), b = o·d, c = |o|² − 1 ≤ 0.
        const double b = glm::dot(o, d), c = glm::dot(o, o) - 1.0;
        t0 = 0.0;
        t1 = -b + std::sqrt(std::max(0.0, b * b - c));
        return t1 > 0.0;
    }
    double majorant() const { return 1.5 * tau; }
    double sigmaExt(const glm::dvec3&) const { return tau; }
};

struct Tally {
    double s = 0, s2 = 0, direct = 0, once = 0, once2 = 0;
};

}  // namespace

SphereResult simulateSphere(const SphereProblem& p, std::uint64_t photons, std::uint64_t seed) {
    p.validate();
    constexpr std::uint64_t k_block = 4096;
    const std::uint64_t blocks = std::max<std::uint64_t>(1, (photons + k_block - 1) / k_block);
    const SphereMedium medium{p.opticalDepth};
    std::vector<Tally> tallies(blocks);
    tbb::parallel_for(std::uint64_t(0), blocks, [&](std::uint64_t block) {
        detail::Rng rng(seed, block);
        Tally t;
        for (std::uint64_t n = 0; n < k_block; ++n) {
            // From the centre, isotropic (the star).
            glm::dvec3 x{0.0};
            glm::dvec3 d = detail::rotateDirection({0.0, 0.0, 1.0}, 2.0 * rng.uniform() - 1.0, rng.uniform());
            double w = 1.0;
            int collisions = 0;
            for (;;) {
                double t0, t1;
                medium.clip(x, d, t0, t1);
                const double s = detail::deltaTrack(medium, x, d, t0, t1, rng, [](const glm::dvec3&) {});
                if (!std::isfinite(s)) break;  // leaves the sphere
                x += s * d;
                w *= p.albedo;  // σ_sct/σ_ext at a real collision (DESIGN.md: weight × a)
                ++collisions;
                if (!detail::roulette(w, rng)) {
                    w = 0.0;
                    break;
                }
                d = detail::rotateDirection(d, p.phase->sampleMu(rng.uniform()), rng.uniform());
            }
            if (w > 0.0) {
                if (collisions > 0) {
                    t.s += w;
                    t.s2 += w * w;
                    if (collisions == 1) t.once += w, t.once2 += w * w;
                } else {
                    t.direct += w;
                }
            }
        }
        tallies[block] = t;
    });
    Tally sum;  // in block order: deterministic
    for (const Tally& t : tallies)
        sum.s += t.s, sum.s2 += t.s2, sum.direct += t.direct, sum.once += t.once, sum.once2 += t.once2;
    const double n = double(blocks * k_block);
    SphereResult out;
    out.photons = blocks * k_block;
    out.escapedScattered = sum.s / n;
    auto se = [n](double s, double s2) { return std::sqrt(std::max(0.0, s2 / n - (s / n) * (s / n)) / (n - 1.0)); };
    out.escapedScatteredError = se(sum.s, sum.s2);
    out.escapedOnce = sum.once / n;
    out.escapedOnceError = se(sum.once, sum.once2);
    out.escapedDirect = sum.direct / n;
    out.absorbed = 1.0 - out.escapedScattered - out.escapedDirect;
    return out;
}

}  // namespace dustdome::accuracy
