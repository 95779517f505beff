#pragma once
// A stable 64-bit hash (FNV-1a) for cache keys: the same inputs give the same key on every
// machine and run, so caches can be shared between render nodes. Not for security.
#include <cstdint>
#include <cstring>
#include <string>
#include <string_view>

namespace dustdome {

class StableHash {
public:
    StableHash& bytes(const void* data, std::size_t n) {
        const auto* p = static_cast<const unsigned char*>(data);
        for (std::size_t i = 0; i < n; ++i) {
            m_state ^= p[i];
            m_state *= 0x100000001b3ull;  // FNV-1a 64-bit prime
        }
        return *this;
    }
    StableHash& add(std::string_view s) {
        const std::uint64_t n = s.size();
        bytes(&n, sizeof n);  // length prefix: ("ab","c") and ("a","bc") differ
        return bytes(s.data(), s.size());
    }
    StableHash& add(double v) {
        if (v == 0.0) v = 0.0;  // +0 and -0 are the same input
        return bytes(&v, sizeof v);
    }
    StableHash& add(std::int64_t v) { return bytes(&v, sizeof v); }
    StableHash& add(std::uint64_t v) { return bytes(&v, sizeof v); }
    StableHash& add(int v) { return add(static_cast<std::int64_t>(v)); }

    std::uint64_t value() const { return m_state; }
    std::string hex() const;  // 16 lowercase hex digits

private:
    std::uint64_t m_state = 0xcbf29ce484222325ull;  // FNV-1a 64-bit offset basis
};

}  // namespace dustdome
