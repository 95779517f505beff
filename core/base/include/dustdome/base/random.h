#pragma once
// The random numbers of dustdome's Monte-Carlo code (the voxel scattering tables in core/optics,
// the reference path tracer in accuracy/): xoshiro256+ (Blackman & Vigna 2018) seeded by
// SplitMix64 (Steele, Lea & Flood 2014). Each caller derives a SplitMix64 state per photon block
// or pixel, so results never depend on which thread ran what.
#include <cstdint>

namespace dustdome {

inline std::uint64_t splitMix64(std::uint64_t& state) {
    std::uint64_t z = (state += 0x9e3779b97f4a7c15ull);
    z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ull;
    z = (z ^ (z >> 27)) * 0x94d049bb133111ebull;
    return z ^ (z >> 31);
}

class Xoshiro256Plus {
public:
    // The four state words are four SplitMix64 draws from `splitMixState`.
    explicit Xoshiro256Plus(std::uint64_t splitMixState) {
        for (auto& w : m_s) w = splitMix64(splitMixState);
    }
    std::uint64_t next() {
        const std::uint64_t result = m_s[0] + m_s[3];
        const std::uint64_t t = m_s[1] << 17;
        m_s[2] ^= m_s[0];
        m_s[3] ^= m_s[1];
        m_s[1] ^= m_s[2];
        m_s[0] ^= m_s[3];
        m_s[2] ^= t;
        m_s[3] = (m_s[3] << 45) | (m_s[3] >> 19);
        return result;
    }
    // Uniform in [0, 1): the top 53 bits.
    double uniform() { return double(next() >> 11) * 0x1.0p-53; }
    // Uniform in (0, 1], for logarithms.
    double uniformOpenZero() { return double((next() >> 11) + 1) * 0x1.0p-53; }

private:
    std::uint64_t m_s[4];
};

}  // namespace dustdome
