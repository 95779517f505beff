#include "dustdome/base/hash.h"

namespace dustdome {
std::string StableHash::hex() const {
    static const char* digits = "0123456789abcdef";
    std::string s(16, '0');
    std::uint64_t v = m_state;
    for (int i = 15; i >= 0; --i) {
        s[static_cast<std::size_t>(i)] = digits[v & 0xf];
        v >>= 4;
    }
    return s;
}
}  // namespace dustdome
