#include "dustdome/volumes/grid.h"

#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstdio>
#include <limits>
#include <utility>

namespace dustdome::volumes {

std::string GridDims::str() const {
    return std::to_string(nx) + "x" + std::to_string(ny) + "x" + std::to_string(nz);
}

void Box::validate(const std::string& what) const {
    for (int a = 0; a < 3; ++a) {
        if (!std::isfinite(origin[a]) || !std::isfinite(size[a]) || !(size[a] > 0.0)) {
            char buf[256];
            std::snprintf(buf, sizeof buf,
                          "%s: box origin (%g, %g, %g) size (%g, %g, %g) pc: every size must be "
                          "positive and finite",
                          what.c_str(), origin.x, origin.y, origin.z, size.x, size.y, size.z);
            throw Error(buf);
        }
    }
}

namespace {
std::atomic<std::uint64_t> g_systemBudget{0};  // 0: half the physical memory
}  // namespace

void MemoryBudget::setSystem(std::uint64_t bytes) {
    g_systemBudget = bytes;
}

MemoryBudget MemoryBudget::system() {
    if (const std::uint64_t b = g_systemBudget.load(); b > 0) return MemoryBudget(b);
    const long pages = sysconf(_SC_PHYS_PAGES);
    const long pageSize = sysconf(_SC_PAGE_SIZE);
    if (pages <= 0 || pageSize <= 0) return MemoryBudget(std::uint64_t{4} << 30);
    return MemoryBudget(static_cast<std::uint64_t>(pages) * static_cast<std::uint64_t>(pageSize) /
                        2);
}

void MemoryBudget::check(std::uint64_t bytes, const std::string& what) const {
    if (bytes <= m_bytes) return;
    throw Error(what + " needs " + formatBytes(bytes) + ", more than the memory budget of " +
                formatBytes(m_bytes) +
                "; lower the resolution or raise the budget (--memory-budget)");
}

std::string formatBytes(std::uint64_t bytes) {
    char buf[64];
    const double b = static_cast<double>(bytes);
    if (bytes >= (std::uint64_t{1} << 60))
        std::snprintf(buf, sizeof buf, "%.1f EiB", b / 1152921504606846976.0);
    else if (bytes >= (std::uint64_t{1} << 50))
        std::snprintf(buf, sizeof buf, "%.1f PiB", b / 1125899906842624.0);
    else if (bytes >= (std::uint64_t{1} << 40))
        std::snprintf(buf, sizeof buf, "%.1f TiB", b / 1099511627776.0);
    else if (bytes >= (std::uint64_t{1} << 30))
        std::snprintf(buf, sizeof buf, "%.1f GiB", b / 1073741824.0);
    else if (bytes >= (std::uint64_t{1} << 20))
        std::snprintf(buf, sizeof buf, "%.1f MiB", b / 1048576.0);
    else if (bytes >= 1024)
        std::snprintf(buf, sizeof buf, "%.1f KiB", b / 1024.0);
    else
        std::snprintf(buf, sizeof buf, "%llu B", static_cast<unsigned long long>(bytes));
    return buf;
}

double dustContent(const DustGrid& grid) {
    double sum = 0.0;
    for (float v : grid.values()) sum += static_cast<double>(v);
    const glm::dvec3 e = grid.voxelSize();
    return sum * e.x * e.y * e.z;
}

bool Box::clipRay(const glm::dvec3& o, const glm::dvec3& d, double& t0, double& t1) const {
    t0 = 0.0;
    t1 = std::numeric_limits<double>::infinity();
    for (int a = 0; a < 3; ++a) {
        const double lo = origin[a], hi = origin[a] + size[a];
        if (d[a] == 0.0) {
            if (o[a] < lo || o[a] > hi) return false;
            continue;
        }
        double ta = (lo - o[a]) / d[a], tb = (hi - o[a]) / d[a];
        if (ta > tb) std::swap(ta, tb);
        t0 = std::max(t0, ta);
        t1 = std::min(t1, tb);
    }
    return t0 < t1;
}

}  // namespace dustdome::volumes
