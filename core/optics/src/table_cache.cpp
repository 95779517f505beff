#include "dustdome/optics/table_cache.h"

#include "dustdome/base/atomic_file.h"
#include "dustdome/base/error.h"
#include "dustdome/base/hash.h"

#include <bit>
#include <cstdint>
#include <cstdlib>
#include <cstring>

namespace dustdome::optics {

static_assert(std::endian::native == std::endian::little,
              "the table cache format is little-endian; add byte swapping for this platform");

namespace {
constexpr char k_magic[8] = {'D', 'D', 'S', 'C', 'T', 'T', 'A', 'B'};
// 2: the grid's forward clamp (TableGrid::muEdgeGap) after its bounds.
constexpr std::uint32_t k_formatVersion = 2;

// The size of a valid entry (encodeTableEntry): magic, version, key length and key, the grid's
// two counts, two bounds and μ clamp, 8 bytes per cell (value and standard error), the checksum.
std::uint64_t entryBytes(std::string_view key, const TableGrid& g) {
    return sizeof k_magic + 4 + 4 + key.size() + 4 + 4 + 8 + 8 + 8 + 8 * std::uint64_t(g.size()) + 8;
}

template <class T>
void put(std::string& out, T v) {
    char b[sizeof(T)];
    std::memcpy(b, &v, sizeof(T));
    out.append(b, sizeof(T));
}

class Reader {
public:
    explicit Reader(std::string_view b) : m_b(b) {}
    template <class T>
    bool get(T& v) {
        if (m_b.size() - m_pos < sizeof(T)) return false;
        std::memcpy(&v, m_b.data() + m_pos, sizeof(T));
        m_pos += sizeof(T);
        return true;
    }
    bool bytes(std::size_t n, std::string_view& v) {
        if (m_b.size() - m_pos < n) return false;
        v = m_b.substr(m_pos, n);
        m_pos += n;
        return true;
    }
    std::size_t pos() const { return m_pos; }

private:
    std::string_view m_b;
    std::size_t m_pos = 0;
};

std::optional<ScatteringTable> reject(std::string* whyNot, const char* why) {
    if (whyNot) *whyNot = why;
    return std::nullopt;
}
}  // namespace

std::filesystem::path defaultCacheDirectory() {
    if (const char* d = std::getenv("DUSTDOME_CACHE_DIR"); d && *d) return d;
    if (const char* x = std::getenv("XDG_CACHE_HOME"); x && *x)
        return std::filesystem::path(x) / "dustdome";
    if (const char* h = std::getenv("HOME"); h && *h)
        return std::filesystem::path(h) / ".cache" / "dustdome";
    return ".dustdome-cache";
}

std::string encodeTableEntry(std::string_view key, const ScatteringTable& table) {
    const TableGrid& g = table.grid();
    std::string out;
    out.reserve(64 + key.size() + 8 * g.size());
    out.append(k_magic, sizeof k_magic);
    put(out, k_formatVersion);
    put(out, std::uint32_t(key.size()));
    out.append(key);
    put(out, std::uint32_t(g.tauCount));
    put(out, std::uint32_t(g.muBins));
    put(out, g.tauMin);
    put(out, g.tauMax);
    put(out, g.muEdgeGap);
    for (float v : table.values()) put(out, v);
    for (float v : table.standardErrors()) put(out, v);
    put(out, StableHash().bytes(out.data(), out.size()).value());
    return out;
}

std::optional<ScatteringTable> decodeTableEntry(std::string_view bytes, std::string_view key,
                                                std::string* whyNot) {
    Reader r(bytes);
    std::string_view magic;
    if (!r.bytes(sizeof k_magic, magic) || magic != std::string_view(k_magic, sizeof k_magic))
        return reject(whyNot, "not a dustdome scattering table");
    std::uint32_t version = 0, keyLen = 0, tauCount = 0, muBins = 0;
    if (!r.get(version)) return reject(whyNot, "truncated header");
    if (version != k_formatVersion) return reject(whyNot, "unknown format version");
    std::string_view storedKey;
    if (!r.get(keyLen) || !r.bytes(keyLen, storedKey)) return reject(whyNot, "truncated key");
    if (storedKey != key) return reject(whyNot, "entry is for another key");
    TableGrid g;
    if (!r.get(tauCount) || !r.get(muBins) || !r.get(g.tauMin) || !r.get(g.tauMax) || !r.get(g.muEdgeGap))
        return reject(whyNot, "truncated header");
    g.tauCount = int(tauCount);
    g.muBins = int(muBins);
    const std::uint64_t n = std::uint64_t(tauCount) * muBins;
    // The exact size the header implies: a truncated or over-long file is rejected before the
    // checksum is even read.
    if (bytes.size() != r.pos() + 8 * n + sizeof(std::uint64_t))
        return reject(whyNot, "file size does not match its header (truncated?)");
    const std::uint64_t expected = StableHash().bytes(bytes.data(), bytes.size() - 8).value();
    std::uint64_t stored = 0;
    std::memcpy(&stored, bytes.data() + bytes.size() - 8, 8);
    if (stored != expected) return reject(whyNot, "checksum mismatch (corrupt)");
    std::vector<float> values(n), stdErr(n);
    std::memcpy(values.data(), bytes.data() + r.pos(), 4 * n);
    std::memcpy(stdErr.data(), bytes.data() + r.pos() + 4 * n, 4 * n);
    try {
        g.validate();
    } catch (const Error&) {
        return reject(whyNot, "invalid grid");
    }
    return ScatteringTable(g, std::move(values), std::move(stdErr));
}

std::string_view cacheOutcomeName(CacheOutcome o) {
    switch (o) {
        case CacheOutcome::Memory:
            return "memory";
        case CacheOutcome::Loaded:
            return "loaded";
        case CacheOutcome::Computed:
            return "computed";
        case CacheOutcome::Recomputed:
            return "recomputed";
    }
    return "?";
}

ScatteringTableCache::ScatteringTableCache(std::filesystem::path directory)
    : m_dir(std::move(directory)) {}

std::filesystem::path ScatteringTableCache::entryPath(const ScatteringTableParams& params) const {
    return m_dir / "scattering" / (StableHash().add(params.cacheKey()).hex() + ".ddtab");
}

std::shared_ptr<const ScatteringTable> ScatteringTableCache::get(
    const ScatteringTableParams& params, CacheOutcome* outcome, Progress* progress,
    std::string* whyRecomputed) {
    params.validate();
    const std::string key = params.cacheKey();
    // One lock for the whole lookup: two threads asking for the same new table compute it once.
    std::lock_guard lock(m_mutex);
    if (auto it = m_memory.find(key); it != m_memory.end()) {
        if (outcome) *outcome = CacheOutcome::Memory;
        return it->second;
    }
    const std::filesystem::path path = entryPath(params);
    // The entry if it is on disk and valid; why it is not otherwise (empty when absent).
    auto load = [&](std::string& why) -> std::shared_ptr<const ScatteringTable> {
        std::error_code ec;
        if (!std::filesystem::exists(path, ec)) return nullptr;
        std::optional<ScatteringTable> t;
        try {
            // A regular file of about the entry's size (twice it, so that decodeTableEntry can
            // say what is wrong with a longer one): a FIFO or a link to /dev/zero in the cache is
            // a bad entry to replace, not something to wait on or read forever.
            t = decodeTableEntry(readFile(path, 2 * entryBytes(key, params.grid) + 4096), key,
                                 &why);
        } catch (const Error& e) {
            why = e.what();
        }
        if (!t) return nullptr;
        auto shared = std::make_shared<const ScatteringTable>(std::move(*t));
        m_memory.emplace(key, shared);
        return shared;
    };
    std::string why;
    if (auto t = load(why)) {
        if (outcome) *outcome = CacheOutcome::Loaded;
        return t;
    }
    const bool stale = !why.empty();
    if (stale && whyRecomputed) *whyRecomputed = why;
    // Compute under the entry's lock; whoever held it before us may have written the entry.
    std::filesystem::path lockPath = path;
    lockPath += ".lock";
    const FileLock entryLock(lockPath, m_lockTimeout);
    if (entryLock.held()) {
        std::string whyAgain;
        if (auto t = load(whyAgain)) {
            if (entryLock.waited()) ++m_waited;
            if (outcome) *outcome = CacheOutcome::Loaded;
            return t;
        }
    } else {
        ++m_unlocked;
    }
    auto shared =
        std::make_shared<const ScatteringTable>(computeScatteringTable(params, nullptr, progress));
    ++m_computed;
    writeFileAtomically(path, encodeTableEntry(key, *shared));
    m_memory.emplace(key, shared);
    if (outcome) *outcome = stale ? CacheOutcome::Recomputed : CacheOutcome::Computed;
    return shared;
}

}  // namespace dustdome::optics
