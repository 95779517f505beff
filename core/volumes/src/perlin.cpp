#include "dustdome/volumes/perlin.h"

#include <algorithm>
#include <cmath>

namespace dustdome::volumes {
namespace {

// splitmix64 (Steele, Lea and Flood, "Fast splittable pseudorandom number generators", 2014).
std::uint64_t splitmix64(std::uint64_t& state) {
    std::uint64_t z = (state += 0x9e3779b97f4a7c15ull);
    z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ull;
    z = (z ^ (z >> 27)) * 0x94d049bb133111ebull;
    return z ^ (z >> 31);
}

// Perlin 2002: fade(t) = 6t^5 - 15t^4 + 10t^3.
inline double fade(double t) {
    return t * t * t * (t * (t * 6.0 - 15.0) + 10.0);
}
inline double lerp(double t, double a, double b) {
    return a + t * (b - a);
}

// Perlin 2002 reference grad(): the 12 directions to the cube's edge midpoints (h = 12..15 repeat
// four of them so that hash & 15 needs no modulo).
inline double grad(int hash, double x, double y, double z) {
    const int h = hash & 15;
    const double u = h < 8 ? x : y;
    const double v = h < 4 ? y : (h == 12 || h == 14 ? x : z);
    return ((h & 1) == 0 ? u : -u) + ((h & 2) == 0 ? v : -v);
}

}  // namespace

PerlinNoise::PerlinNoise(std::uint32_t seed) {
    std::array<std::uint8_t, 256> p{};
    for (int i = 0; i < 256; ++i) p[i] = static_cast<std::uint8_t>(i);
    std::uint64_t state = seed;
    for (int i = 255; i > 0; --i) {  // Fisher-Yates; the modulo bias (2^-56) is irrelevant here
        const int j = static_cast<int>(splitmix64(state) % static_cast<std::uint64_t>(i + 1));
        std::swap(p[i], p[j]);
    }
    for (int i = 0; i < 512; ++i) m_perm[i] = p[i & 255];
}

double PerlinNoise::noise(const glm::dvec3& q) const {
    const double fx = std::floor(q.x), fy = std::floor(q.y), fz = std::floor(q.z);
    const int X = static_cast<int>(static_cast<long long>(fx) & 255);
    const int Y = static_cast<int>(static_cast<long long>(fy) & 255);
    const int Z = static_cast<int>(static_cast<long long>(fz) & 255);
    const double x = q.x - fx, y = q.y - fy, z = q.z - fz;
    const double u = fade(x), v = fade(y), w = fade(z);
    const auto& p = m_perm;
    const int A = p[X] + Y, AA = p[A] + Z, AB = p[A + 1] + Z;
    const int B = p[X + 1] + Y, BA = p[B] + Z, BB = p[B + 1] + Z;
    return lerp(
        w,
        lerp(v, lerp(u, grad(p[AA], x, y, z), grad(p[BA], x - 1, y, z)),
             lerp(u, grad(p[AB], x, y - 1, z), grad(p[BB], x - 1, y - 1, z))),
        lerp(v, lerp(u, grad(p[AA + 1], x, y, z - 1), grad(p[BA + 1], x - 1, y, z - 1)),
             lerp(u, grad(p[AB + 1], x, y - 1, z - 1), grad(p[BB + 1], x - 1, y - 1, z - 1))));
}

void PerlinNoise::fractalRow(const double* xs, int count, double y, double z, int octaves,
                             double persistence, double* out) const {
    for (int i = 0; i < count; ++i) out[i] = 0.0;
    double amplitude = 1.0, norm = 0.0, frequency = 1.0;
    const auto& p = m_perm;
    for (int o = 0; o < octaves; ++o) {
        // The same arithmetic as noise(), with the y and z parts hoisted out of the row and the
        // eight corner hashes reused while the point stays in one lattice cell.
        const double qy = y * frequency, qz = z * frequency;
        const double fy = std::floor(qy), fz = std::floor(qz);
        const int Y = static_cast<int>(static_cast<long long>(fy) & 255);
        const int Z = static_cast<int>(static_cast<long long>(fz) & 255);
        const double yy = qy - fy, zz = qz - fz;
        const double v = fade(yy), w = fade(zz);
        long long lastCell = 0;
        bool haveCell = false;
        int hAA = 0, hBA = 0, hAB = 0, hBB = 0, hAA1 = 0, hBA1 = 0, hAB1 = 0, hBB1 = 0;
        for (int i = 0; i < count; ++i) {
            const double qx = xs[i] * frequency;
            const double fx = std::floor(qx);
            const long long cell = static_cast<long long>(fx);
            if (!haveCell || cell != lastCell) {
                const int X = static_cast<int>(cell & 255);
                const int A = p[X] + Y, AA = p[A] + Z, AB = p[A + 1] + Z;
                const int B = p[X + 1] + Y, BA = p[B] + Z, BB = p[B + 1] + Z;
                hAA = p[AA], hBA = p[BA], hAB = p[AB], hBB = p[BB];
                hAA1 = p[AA + 1], hBA1 = p[BA + 1], hAB1 = p[AB + 1], hBB1 = p[BB + 1];
                lastCell = cell;
                haveCell = true;
            }
            const double x = qx - fx;
            const double u = fade(x);
            const double n = lerp(
                w,
                lerp(v, lerp(u, grad(hAA, x, yy, zz), grad(hBA, x - 1, yy, zz)),
                     lerp(u, grad(hAB, x, yy - 1, zz), grad(hBB, x - 1, yy - 1, zz))),
                lerp(v, lerp(u, grad(hAA1, x, yy, zz - 1), grad(hBA1, x - 1, yy, zz - 1)),
                     lerp(u, grad(hAB1, x, yy - 1, zz - 1), grad(hBB1, x - 1, yy - 1, zz - 1))));
            out[i] += amplitude * n;
        }
        norm += amplitude;
        amplitude *= persistence;
        frequency *= 2.0;
    }
    if (norm > 0.0)
        for (int i = 0; i < count; ++i) out[i] /= norm;
}

double PerlinNoise::fractal(const glm::dvec3& p, int octaves, double persistence) const {
    double sum = 0.0, amplitude = 1.0, norm = 0.0, frequency = 1.0;
    for (int o = 0; o < octaves; ++o) {
        sum += amplitude * noise(p * frequency);
        norm += amplitude;
        amplitude *= persistence;
        frequency *= 2.0;
    }
    return norm > 0.0 ? sum / norm : 0.0;
}

PerlinNoise::Octaves PerlinNoise::fractalAndRidged(const glm::dvec3& p, int octaves,
                                                   double persistence) const {
    Octaves sum;
    double amplitude = 1.0, norm = 0.0, frequency = 1.0, weight = 1.0;
    for (int o = 0; o < octaves; ++o) {
        const double n = noise(p * frequency);
        sum.fbm += amplitude * n;
        // Musgrave's RidgedMultifractal (perlin.h): signal = (offset - |n|)^2 * weight.
        double signal = 1.0 - std::abs(n);
        signal *= signal * weight;
        sum.ridged += amplitude * signal;
        weight = std::clamp(2.0 * signal, 0.0, 1.0);
        norm += amplitude;
        amplitude *= persistence;
        frequency *= 2.0;
    }
    if (norm > 0.0) {
        sum.fbm /= norm;
        sum.ridged /= norm;
    }
    return sum;
}

}  // namespace dustdome::volumes
