#pragma once
// 3D gradient noise after K. Perlin, "Improving Noise", SIGGRAPH 2002 (ACM TOG 21(3) 681-682):
// quintic fade 6t^5 - 15t^4 + 10t^3 (C2 across cell faces) and the 12 cube-edge gradients picked
// by hash & 15. The permutation table is shuffled from a seed with our own Fisher-Yates on
// splitmix64, not std::shuffle, so that a seed gives the same noise with every standard library
// (the generator must be deterministic for a seed, issue 5 item 3).
#include <array>
#include <cstdint>

#include <glm/vec3.hpp>

namespace dustdome::volumes {

class PerlinNoise {
public:
    explicit PerlinNoise(std::uint32_t seed);

    // Noise in about [-1, 1], zero at every integer lattice point, period 256 on each axis.
    double noise(const glm::dvec3& p) const;

    // Fractal sum of `octaves` octaves, octave o at frequency 2^o with amplitude persistence^o,
    // divided by the sum of the amplitudes so that the result stays in about [-1, 1].
    double fractal(const glm::dvec3& p, int octaves, double persistence) const;

    // fractal() at the points (xs[i], y, z), i < count, bit for bit: a row of voxels shares the
    // lattice cell's hashes between neighbours, which makes generating a grid about twice as fast.
    void fractalRow(const double* xs, int count, double y, double z, int octaves,
                    double persistence, double* out) const;

    // fractal() (`fbm`) and a ridged multifractal (`ridged`) from the same octaves' noise values.
    // The ridged sum is Musgrave's RidgedMultifractal (Ebert et al., "Texturing and Modeling: A
    // Procedural Approach", 3rd ed. 2003, ch. 16) with offset 1 and gain 2: octave o adds
    // persistence^o * w_o * (1 - |noise|)^2, the weight w_o = clamp(2 * previous signal, 0, 1)
    // putting fine detail on the ridges only. Each octave's signal peaks on the noise's zero set,
    // a surface: sheets, seen edge-on as filaments. Divided by the sum of the amplitudes, it
    // lies in [0, 1].
    struct Octaves {
        double fbm = 0.0, ridged = 0.0;
    };
    Octaves fractalAndRidged(const glm::dvec3& p, int octaves, double persistence) const;

private:
    std::array<std::uint8_t, 512> m_perm{};  // the permutation, repeated to avoid wrapping
};

}  // namespace dustdome::volumes
