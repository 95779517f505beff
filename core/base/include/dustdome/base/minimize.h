#pragma once
// One-dimensional minimization shared by the libraries.
#include <cmath>

namespace dustdome {

// Golden-section search (Kiefer 1953) for the minimum of f, unimodal on [lo, hi]: the bracket
// shrinks by 1/φ per evaluation of f, until it is at most `tolerance` wide. Returns the final
// bracket's midpoint. f is evaluated at the two interior points first (lower one first), then
// at one new point per step.
template <typename F>
double goldenSectionMinimum(F&& f, double lo, double hi, double tolerance) {
    const double phi = 0.5 * (std::sqrt(5.0) - 1.0);
    double a = lo, b = hi;
    double c = b - phi * (b - a), d = a + phi * (b - a);
    double fc = f(c), fd = f(d);
    while (b - a > tolerance) {
        if (fc < fd) {
            b = d;
            d = c;
            fd = fc;
            c = b - phi * (b - a);
            fc = f(c);
        } else {
            a = c;
            c = d;
            fc = fd;
            d = a + phi * (b - a);
            fd = f(d);
        }
    }
    return 0.5 * (a + b);
}

}  // namespace dustdome
