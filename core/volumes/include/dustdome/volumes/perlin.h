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

private:
    std::array<std::uint8_t, 512> m_perm{};  // the permutation, repeated to avoid wrapping
};

}  // namespace dustdome::volumes
