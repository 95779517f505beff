// The uniform dust sphere of issue 21: the exact Monte-Carlo against the published values, and the
// renderer's escaping fraction against it.
#include "dustdome/accuracy/sphere.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>

using namespace dustdome;

TEST(UniformSphere, ExactMonteCarloReproducesThePublishedValues) {
    // DIRTY's values for a = g = 0.6 (sphere.h): all orders 0.0555, 0.2825, 0.0747 and single
    // scattering alone 0.0537, 0.2001, 0.0146 at τ = 0.1, 1, 5; at a = 1 every photon that
    // interacts escapes, 1 − e^{−τ}, and the unscattered fraction is e^{−τ} at any albedo.
    // Tolerances: 3.5 standard errors of this run plus the publication's last digit (±0.00005);
    // the all-orders values come from a Monte-Carlo code (Gordon et al. 2001) whose own noise is
    // not published with them, so those get 1% more: measured here +0.4%, +0.7%, +1.1% (this
    // run's single scattering, the a = 1 energy and the direct light agree within the noise).
    const optics::HenyeyGreenstein hg(0.6);
    struct Case {
        double tau, albedo, published, publishedOnce;
    };
    for (const Case& c : {Case{0.1, 0.6, 0.0555, 0.0537}, Case{1.0, 0.6, 0.2825, 0.2001}, Case{5.0, 0.6, 0.0747, 0.0146},
                          Case{1.0, 1.0, 1.0 - std::exp(-1.0), -1.0}, Case{5.0, 1.0, 1.0 - std::exp(-5.0), -1.0}}) {
        const accuracy::SphereResult r =
            accuracy::simulateSphere({.opticalDepth = c.tau, .albedo = c.albedo, .phase = &hg}, 1u << 18, 3);
        std::printf("tau %g a %g: %.5f +- %.5f (published %.4f), once %.5f +- %.5f, direct %.5f (e^-tau %.5f)\n",
                    c.tau, c.albedo, r.escapedScattered, r.escapedScatteredError, c.published, r.escapedOnce,
                    r.escapedOnceError, r.escapedDirect, std::exp(-c.tau));
        const bool exact = c.albedo == 1.0;
        EXPECT_NEAR(r.escapedScattered, c.published,
                    3.5 * r.escapedScatteredError + (exact ? 1e-12 : 5e-5 + 0.01 * c.published))
            << "tau " << c.tau;
        if (c.publishedOnce > 0) {
            EXPECT_NEAR(r.escapedOnce, c.publishedOnce, 3.5 * r.escapedOnceError + 5e-5) << "tau " << c.tau;
        }
        // The unscattered fraction is a binomial count with p = e^{−τ}.
        const double p = std::exp(-c.tau);
        EXPECT_NEAR(r.escapedDirect, p, 3.5 * std::sqrt(p * (1 - p) / double(r.photons)) + 1e-12);
    }
}
