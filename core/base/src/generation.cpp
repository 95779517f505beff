#include "dustdome/base/generation.h"

#include <atomic>

namespace dustdome {

std::uint64_t Generation::next() {
    static std::atomic<std::uint64_t> counter{0};
    return counter.fetch_add(1, std::memory_order_relaxed) + 1;
}

}  // namespace dustdome
