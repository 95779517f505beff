#include "dustdome/timeline/curve.h"

#include "dustdome/base/check.h"

#include <algorithm>
#include <cmath>

#include <glm/geometric.hpp>
#include <glm/mat3x3.hpp>

namespace dustdome::timeline {

namespace {
constexpr std::array<InterpolationName, 7> k_interpolations{{
    {"step", Interpolation::Step, "hold the key's value until the next key"},
    {"linear", Interpolation::Linear, "straight line to the next key"},
    {"bezier", Interpolation::Bezier,
     "cubic Bezier with auto-clamped handles (default): smooth, flat at extremes and at the "
     "ends, never overshoots monotone keys"},
    {"catmull_rom", Interpolation::CatmullRom,
     "centripetal Catmull-Rom spline through the neighbouring keys (may overshoot)"},
    {"ease_in", Interpolation::EaseIn, "starts slowly, arrives at full speed (quadratic)"},
    {"ease_out", Interpolation::EaseOut, "leaves at full speed, arrives slowly (quadratic)"},
    {"ease_in_out", Interpolation::EaseInOut, "starts and arrives slowly (smoothstep)"},
}};

// Index of the segment containing t: the last key with time <= t (t inside the key range).
std::size_t findSegment(const std::vector<double>& times, double t) {
    const auto it = std::upper_bound(times.begin(), times.end(), t);
    return static_cast<std::size_t>(it - times.begin()) - 1;
}

template <int N>
double distance(const glm::vec<N, double, glm::defaultp>& a,
                const glm::vec<N, double, glm::defaultp>& b) {
    return glm::length(b - a);
}
}  // namespace

std::span<const InterpolationName> interpolationNames() {
    return k_interpolations;
}

std::string_view toString(Interpolation mode) {
    for (const InterpolationName& n : k_interpolations)
        if (n.mode == mode) return n.name;
    return "?";
}

double easeSegment(Interpolation mode, double u) {
    // Robert Penner's easing equations (quadratic in/out) and the smoothstep polynomial 3u^2-2u^3
    // (the cubic Hermite with zero end slopes). All are monotone on [0, 1] with exact ends.
    switch (mode) {
        case Interpolation::EaseIn:
            return u * u;
        case Interpolation::EaseOut:
            return u * (2.0 - u);
        case Interpolation::EaseInOut:
            return u * u * (3.0 - 2.0 * u);
        default:
            return u;
    }
}

template <int N>
Curve<N>::Curve(std::vector<Key> keys) {
    DD_CHECK(!keys.empty());
    const std::size_t n = keys.size();
    m_t.reserve(n);
    m_v.reserve(n);
    m_interp.reserve(n);
    for (std::size_t i = 0; i < n; ++i) {
        DD_CHECK(std::isfinite(keys[i].t));
        DD_CHECK(i == 0 || keys[i].t > keys[i - 1].t);
        m_t.push_back(keys[i].t);
        m_v.push_back(keys[i].value);
        m_interp.push_back(keys[i].interp);
    }
    // Auto-clamped Bezier handles. A key's handles lie on the line through it with slope m and
    // reach a third of the way into each adjacent segment, so the Bezier's time coordinate is
    // linear in its parameter (time never runs backwards) and the segment equals the cubic
    // Hermite interpolant with end slopes m_i, m_{i+1}. The slope is the Fritsch-Butland
    // weighted harmonic mean of the adjacent secant slopes (F. N. Fritsch and J. Butland, "A
    // method for constructing local monotone piecewise cubic interpolants", SIAM J. Sci. Stat.
    // Comput. 5(2), 1984; the formula of MATLAB's pchip, see C. Moler, Numerical Computing with
    // MATLAB, section 3.4): it is zero where the secants differ in sign or one is zero (a flat
    // handle at an extremum, as Blender's "auto clamped" handles) and satisfies the Fritsch-
    // Carlson bound |m| <= 3 min(|d|) that keeps monotone data monotone (Fritsch and Carlson,
    // SIAM J. Numer. Anal. 17(2), 1980). End keys get flat handles, as Blender's auto-clamped
    // handles have with constant extrapolation.
    m_slope.assign(n, Value(0.0));
    for (std::size_t i = 1; i + 1 < n; ++i) {
        const double h0 = m_t[i] - m_t[i - 1];
        const double h1 = m_t[i + 1] - m_t[i];
        const double w1 = 2.0 * h1 + h0;
        const double w2 = h1 + 2.0 * h0;
        for (int c = 0; c < N; ++c) {
            const double d0 = (m_v[i][c] - m_v[i - 1][c]) / h0;
            const double d1 = (m_v[i + 1][c] - m_v[i][c]) / h1;
            if (!(d0 * d1 > 0.0) || !std::isfinite(d0) || !std::isfinite(d1)) continue;
            m_slope[i][c] = (w1 + w2) / (w1 / d0 + w2 / d1);
        }
    }
}

template <int N>
typename Curve<N>::Value Curve<N>::catmullRom(std::size_t i, double u) const {
    // Centripetal Catmull-Rom (alpha = 1/2) in the Barry-Goldman pyramidal form, as in C. Yuksel,
    // S. Schaefer and J. Keyser, "Parameterization and applications of Catmull-Rom curves",
    // Computer-Aided Design 43(7), 2011, eq. 1-3: knot intervals are |P_{j+1} - P_j|^(1/2); the
    // centripetal choice never forms cusps or self-intersections within a segment. Missing end
    // neighbours are reflected (P_{-1} = 2 P_0 - P_1); coincident neighbours are treated the same.
    const Value p1 = m_v[i], p2 = m_v[i + 1];
    const double d12 = std::sqrt(distance<N>(p1, p2));
    if (!(d12 > 0.0)) return p1;  // a segment that does not move
    Value p0 = i > 0 ? m_v[i - 1] : 2.0 * p1 - p2;
    Value p3 = i + 2 < m_v.size() ? m_v[i + 2] : 2.0 * p2 - p1;
    double d01 = std::sqrt(distance<N>(p0, p1));
    double d23 = std::sqrt(distance<N>(p2, p3));
    if (!(d01 > 0.0)) {
        p0 = 2.0 * p1 - p2;
        d01 = d12;
    }
    if (!(d23 > 0.0)) {
        p3 = 2.0 * p2 - p1;
        d23 = d12;
    }
    const double t0 = 0.0, t1 = d01, t2 = t1 + d12, t3 = t2 + d23;
    const double t = t1 + u * d12;
    const Value a1 = ((t1 - t) * p0 + (t - t0) * p1) / (t1 - t0);
    const Value a2 = ((t2 - t) * p1 + (t - t1) * p2) / (t2 - t1);
    const Value a3 = ((t3 - t) * p2 + (t - t2) * p3) / (t3 - t2);
    const Value b1 = ((t2 - t) * a1 + (t - t0) * a2) / (t2 - t0);
    const Value b2 = ((t3 - t) * a2 + (t - t1) * a3) / (t3 - t1);
    return ((t2 - t) * b1 + (t - t1) * b2) / (t2 - t1);
}

template <int N>
typename Curve<N>::Value Curve<N>::segment(std::size_t i, double t) const {
    const double h = m_t[i + 1] - m_t[i];
    const double u = (t - m_t[i]) / h;
    if (u <= 0.0) return m_v[i];  // exact values at keys
    const Value& v0 = m_v[i];
    const Value& v1 = m_v[i + 1];
    switch (m_interp[i]) {
        case Interpolation::Step:
            return v0;
        case Interpolation::Linear:
            return v0 + u * (v1 - v0);
        case Interpolation::EaseIn:
        case Interpolation::EaseOut:
        case Interpolation::EaseInOut:
            return v0 + easeSegment(m_interp[i], u) * (v1 - v0);
        case Interpolation::CatmullRom:
            return catmullRom(i, u);
        case Interpolation::Bezier:
            break;
    }
    // Cubic Hermite basis (equivalently the Bezier with control values v0 + m0 h/3 and
    // v1 - m1 h/3 at times a third of the way in).
    const double u2 = u * u, u3 = u2 * u;
    const double h00 = 2 * u3 - 3 * u2 + 1, h10 = u3 - 2 * u2 + u;
    const double h01 = -2 * u3 + 3 * u2, h11 = u3 - u2;
    return h00 * v0 + (h10 * h) * m_slope[i] + h01 * v1 + (h11 * h) * m_slope[i + 1];
}

template <int N>
typename Curve<N>::Value Curve<N>::evaluateShape(double t) const {
    if (!(t > m_t.front())) return m_v.front();  // also holds for NaN input
    if (t >= m_t.back()) return m_v.back();
    return segment(findSegment(m_t, t), t);
}

template <int N>
typename Curve<N>::Value Curve<N>::evaluate(double t) const {
    if (!m_constantSpeed) return evaluateShape(t);
    const double total = pathLength();
    if (!(total > 0.0)) return m_v.front();  // a zero-length path stays put
    double p;
    if (!m_progress.empty()) {
        p = m_progress.front().evaluate(t).x;
    } else {
        const double span = m_t.back() - m_t.front();
        p = span > 0.0 ? (t - m_t.front()) / span : 1.0;
    }
    if (!(p > 0.0)) return m_v.front();
    if (p >= 1.0) return m_v.back();
    // Invert the cumulative length table by bisection and linear interpolation within the
    // sample interval (the table method of B. Guenter and R. Parent, "Computing the arc length of
    // parametric curves", IEEE CG&A 10(3), 1990).
    const double s = p * total;
    const auto it = std::upper_bound(m_arcLength.begin(), m_arcLength.end(), s);
    const std::size_t j = static_cast<std::size_t>(it - m_arcLength.begin()) - 1;
    const double l0 = m_arcLength[j], l1 = m_arcLength[j + 1];
    if (!(l1 > l0)) return evaluateShape(m_arcTime[j]);
    // Within the sample interval the chord from its start is monotone in time; bisect for the
    // time where it equals the remaining length, so that the speed stays constant even where the
    // curve's own parameter speed varies quickly (near flat Bezier handles).
    const double t0 = m_arcTime[j], t1 = m_arcTime[j + 1];
    const Value start = evaluateShape(t0);
    const double want = (s - l0) / (l1 - l0) * distance<N>(start, evaluateShape(t1));
    double lo = t0, hi = t1, dlo = 0.0, dhi = distance<N>(start, evaluateShape(t1));
    for (int step = 0; step < 20; ++step) {
        const double mid = 0.5 * (lo + hi);
        const double d = distance<N>(start, evaluateShape(mid));
        if (d < want) {
            lo = mid;
            dlo = d;
        } else {
            hi = mid;
            dhi = d;
        }
    }
    // The remaining bracket is tiny: the chord is linear in time across it.
    const double f = dhi > dlo ? std::clamp((want - dlo) / (dhi - dlo), 0.0, 1.0) : 0.0;
    return evaluateShape(lo + f * (hi - lo));
}

template <int N>
void Curve<N>::setConstantSpeed(const Curve<1>* progress) {
    m_constantSpeed = true;
    m_progress.clear();
    if (progress) m_progress.push_back(*progress);
    m_arcTime.clear();
    m_arcLength.clear();
    // Sample every segment densely; the chord sum converges quadratically to the arc length.
    // The table is capped at about 2^20 samples so that 10^4-key paths stay cheap to load.
    const std::size_t segments = m_t.size() - 1;
    const std::size_t perSegment =
        segments == 0 ? 1 : std::clamp<std::size_t>((std::size_t{1} << 20) / segments, 8, 256);
    m_arcTime.reserve(segments * perSegment + 1);
    m_arcLength.reserve(segments * perSegment + 1);
    m_arcTime.push_back(m_t.front());
    m_arcLength.push_back(0.0);
    Value prev = m_v.front();
    for (std::size_t i = 0; i < segments; ++i) {
        for (std::size_t k = 1; k <= perSegment; ++k) {
            const double t = k == perSegment
                                 ? m_t[i + 1]
                                 : m_t[i] + (m_t[i + 1] - m_t[i]) * static_cast<double>(k) /
                                                static_cast<double>(perSegment);
            const Value v = k == perSegment ? m_v[i + 1] : segment(i, t);
            m_arcTime.push_back(t);
            m_arcLength.push_back(m_arcLength.back() + distance<N>(prev, v));
            prev = v;
        }
    }
}

template class Curve<1>;
template class Curve<3>;

// ---- Orientations --------------------------------------------------------------------------

glm::dquat slerp(const glm::dquat& a, const glm::dquat& b, double u) {
    // K. Shoemake, "Animating rotation with quaternion curves", SIGGRAPH 1985:
    // slerp(a, b; u) = [sin((1-u) th) a + sin(u th) b] / sin(th), cos(th) = a.b. Near th = 0 the
    // normalized lerp is used (it agrees to O(th^2)) to avoid dividing by a vanishing sine.
    const double c = std::clamp(glm::dot(a, b), -1.0, 1.0);
    if (c > 0.9995) {
        const glm::dquat q = a + u * (b - a);
        return glm::normalize(q);
    }
    const double th = std::acos(c);
    const double s = std::sin(th);
    const double wa = std::sin((1.0 - u) * th) / s, wb = std::sin(u * th) / s;
    return glm::normalize(glm::dquat(wa * a.w + wb * b.w, wa * a.x + wb * b.x, wa * a.y + wb * b.y,
                                     wa * a.z + wb * b.z));
}

glm::dquat quatLog(const glm::dquat& q) {
    const glm::dvec3 v(q.x, q.y, q.z);
    const double s = glm::length(v);
    if (s < 1e-300) return glm::dquat(0, 0, 0, 0);
    const double th = std::atan2(s, q.w);
    const glm::dvec3 r = v * (th / s);
    return glm::dquat(0, r.x, r.y, r.z);
}

glm::dquat quatExp(const glm::dquat& q) {
    const glm::dvec3 v(q.x, q.y, q.z);
    const double th = glm::length(v);
    // sin(th)/th by its series near 0 so that tiny rotations stay exact.
    const double k = th < 1e-8 ? 1.0 - th * th / 6.0 : std::sin(th) / th;
    return glm::dquat(std::cos(th), k * v.x, k * v.y, k * v.z);
}

OrientationCurve::OrientationCurve(std::vector<Key> keys) {
    DD_CHECK(!keys.empty());
    const std::size_t n = keys.size();
    for (std::size_t i = 0; i < n; ++i) {
        DD_CHECK(std::isfinite(keys[i].t));
        DD_CHECK(i == 0 || keys[i].t > keys[i - 1].t);
        const double len = glm::length(keys[i].value);
        DD_CHECK(len > 0.0 && std::isfinite(len));
        glm::dquat q = keys[i].value / len;
        // q and -q are the same rotation; keeping consecutive keys in one hemisphere makes every
        // slerp take the shorter arc (Shoemake 1985, section 5).
        if (i > 0 && glm::dot(m_q.back(), q) < 0.0) q = -q;
        m_t.push_back(keys[i].t);
        m_q.push_back(q);
        m_interp.push_back(keys[i].interp);
    }
    // Squad control points (K. Shoemake, "Quaternion calculus and fast animation", SIGGRAPH 1987
    // course notes): s_i = q_i exp(-(log(q_i^-1 q_{i+1}) + log(q_i^-1 q_{i-1})) / 4); the end
    // keys use s = q, which makes the curve start and end with zero angular acceleration.
    m_s = m_q;
    for (std::size_t i = 1; i + 1 < n; ++i) {
        const glm::dquat inv = glm::conjugate(m_q[i]);
        const glm::dquat l1 = quatLog(inv * m_q[i + 1]);
        const glm::dquat l0 = quatLog(inv * m_q[i - 1]);
        m_s[i] = glm::normalize(m_q[i] * quatExp((l1 + l0) * -0.25));
    }
}

glm::dquat OrientationCurve::evaluate(double t) const {
    if (!(t > m_t.front())) return m_q.front();
    if (t >= m_t.back()) return m_q.back();
    const std::size_t i = findSegment(m_t, t);
    const double u = (t - m_t[i]) / (m_t[i + 1] - m_t[i]);
    if (u <= 0.0) return m_q[i];
    switch (m_interp[i]) {
        case Interpolation::Step:
            return m_q[i];
        case Interpolation::Linear:
            return slerp(m_q[i], m_q[i + 1], u);
        case Interpolation::EaseIn:
        case Interpolation::EaseOut:
        case Interpolation::EaseInOut:
            return slerp(m_q[i], m_q[i + 1], easeSegment(m_interp[i], u));
        case Interpolation::Bezier:
        case Interpolation::CatmullRom:
            break;
    }
    // squad(q_i, q_{i+1}, s_i, s_{i+1}; u) = slerp(slerp(q_i, q_{i+1}; u),
    //                                             slerp(s_i, s_{i+1}; u); 2u(1-u))  (Shoemake 1987)
    return slerp(slerp(m_q[i], m_q[i + 1], u), slerp(m_s[i], m_s[i + 1], u), 2.0 * u * (1.0 - u));
}

}  // namespace dustdome::timeline
