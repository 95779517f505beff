#pragma once
// Keyframed curves: the one representation of every animatable value (a constant is a curve with
// one key). Times are in seconds. Each key's interpolation mode governs the segment that starts at
// it (as in Blender's graph editor); before the first key and after the last the value holds.
#include <array>
#include <cstdint>
#include <span>
#include <string_view>
#include <vector>

#include <glm/ext/vector_double1.hpp>
#include <glm/gtc/quaternion.hpp>
#include <glm/vec3.hpp>

namespace dustdome::timeline {

// Stored in show files by name; never renumber, only add.
enum class Interpolation {
    Step = 0,        // hold the key's value until the next key
    Linear = 1,      // straight line
    Bezier = 2,      // cubic Bezier with auto-clamped handles (the default)
    CatmullRom = 3,  // centripetal Catmull-Rom through the neighbouring keys
    EaseIn = 4,      // starts slowly, arrives at full speed
    EaseOut = 5,     // leaves at full speed, arrives slowly
    EaseInOut = 6,   // starts and arrives slowly
};

struct InterpolationName {
    std::string_view name;
    Interpolation mode;
    std::string_view doc;
};
std::span<const InterpolationName> interpolationNames();
std::string_view toString(Interpolation mode);

// Easing of a segment's normalized time u in [0, 1] for the ease presets.
double easeSegment(Interpolation mode, double u);

// A curve of N-component vectors (N = 1 for scalars, 3 for points, directions and colors).
// Bezier and ease presets act per component; Catmull-Rom and constant speed act on the value as
// a point in N dimensions.
template <int N>
class Curve {
public:
    using Value = glm::vec<N, double, glm::defaultp>;
    struct Key {
        double t = 0;  // seconds
        Value value{0.0};
        Interpolation interp = Interpolation::Bezier;  // of the segment from this key to the next
    };

    Curve() : Curve(std::vector<Key>{Key{}}) {}
    // Keys must be non-empty with strictly increasing, finite times (checked by the parser;
    // DD_CHECK here).
    explicit Curve(std::vector<Key> keys);

    Value evaluate(double t) const;
    bool isConstant() const { return m_t.size() == 1; }
    std::size_t keyCount() const { return m_t.size(); }
    double startTime() const { return m_t.front(); }
    double endTime() const { return m_t.back(); }

    // Constant speed along the path (arc-length reparametrization): the curve's keys then only
    // shape the path; the point travels the fraction progress(t) of the path's length at time t.
    // Without a progress curve the speed is constant from the first key's time to the last's.
    void setConstantSpeed(const Curve<1>* progress);
    bool constantSpeed() const { return m_constantSpeed; }
    double pathLength() const { return m_arcLength.empty() ? 0.0 : m_arcLength.back(); }

    // The curve's shape at time t, ignoring any constant-speed reparametrization.
    Value evaluateShape(double t) const;

private:
    Value segment(std::size_t i, double t) const;
    Value catmullRom(std::size_t i, double u) const;

    std::vector<double> m_t;
    std::vector<Value> m_v;
    std::vector<Interpolation> m_interp;
    std::vector<Value> m_slope;  // dv/dt at each key for Bezier segments (auto-clamped)

    bool m_constantSpeed = false;
    std::vector<Curve<1>> m_progress;  // zero or one progress curve
    std::vector<double> m_arcTime;     // sample times of the arc-length table
    std::vector<double> m_arcLength;   // cumulative path length at those times
};

extern template class Curve<1>;
extern template class Curve<3>;
using ScalarCurve = Curve<1>;
using Vec3Curve = Curve<3>;

// A curve of orientations (unit quaternions, glm order w, x, y, z). Keys are brought into one
// hemisphere so that every segment takes the shorter arc. Linear: slerp; ease presets: slerp with
// eased time; Bezier and Catmull-Rom: Shoemake's squad, smooth across keys; step: hold.
class OrientationCurve {
public:
    struct Key {
        double t = 0;
        glm::dquat value{1, 0, 0, 0};
        Interpolation interp = Interpolation::Bezier;
    };
    OrientationCurve() : OrientationCurve(std::vector<Key>{Key{}}) {}
    explicit OrientationCurve(std::vector<Key> keys);  // values need not be normalized (non-zero)

    glm::dquat evaluate(double t) const;
    bool isConstant() const { return m_t.size() == 1; }
    std::size_t keyCount() const { return m_t.size(); }

private:
    std::vector<double> m_t;
    std::vector<glm::dquat> m_q;
    std::vector<glm::dquat> m_s;  // squad control points
    std::vector<Interpolation> m_interp;
};

// Quaternion helpers, exposed for tests.
glm::dquat slerp(const glm::dquat& a, const glm::dquat& b, double u);  // no hemisphere flip
glm::dquat quatLog(const glm::dquat& q);                               // unit q -> (0, v)
glm::dquat quatExp(const glm::dquat& q);                               // (0, v) -> unit

}  // namespace dustdome::timeline
