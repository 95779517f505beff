#pragma once
// On-disk cache of scattering tables, so that a show never recomputes a table it has used
// before. An entry is named by a hash of the table's full key (ScatteringTableParams::cacheKey:
// every input and the code versions) and stores the full key, checked on load against hash
// collisions. A missing, truncated, corrupt (checksum) or foreign entry is recomputed and
// rewritten, never used.
//
// Entry format (".ddtab", little-endian; fields are only ever added, never reordered):
//   char[8]  magic "DDSCTTAB"
//   u32      format version (1)
//   u32      key length K, then K bytes of key text
//   u32      tau count, u32 mu bins, f64 tau min, f64 tau max
//   f32[n]   S values, n = tau count × mu bins, row-major (τ rows, μ bins)
//   f32[n]   their standard errors
//   u64      FNV-1a 64 (StableHash) of every preceding byte
#include "dustdome/optics/scattering_table.h"

#include <filesystem>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <string_view>

namespace dustdome::optics {

// $DUSTDOME_CACHE_DIR, else $XDG_CACHE_HOME/dustdome, else $HOME/.cache/dustdome, else
// ./.dustdome-cache.
std::filesystem::path defaultCacheDirectory();

// Serialization of one entry (exposed for tests).
std::string encodeTableEntry(std::string_view key, const ScatteringTable& table);
// The table if bytes are a complete, uncorrupted entry for exactly this key; otherwise nothing,
// and *whyNot says what was wrong.
std::optional<ScatteringTable> decodeTableEntry(std::string_view bytes, std::string_view key,
                                                std::string* whyNot = nullptr);

enum class CacheOutcome { Memory, Loaded, Computed, Recomputed };
std::string_view cacheOutcomeName(CacheOutcome o);

class ScatteringTableCache {
public:
    explicit ScatteringTableCache(std::filesystem::path directory = defaultCacheDirectory());

    const std::filesystem::path& directory() const { return m_dir; }
    std::filesystem::path entryPath(const ScatteringTableParams& params) const;

    // The table for params: from memory, else from disk, else computed (and written atomically).
    // Thread-safe. outcome, if given, says which; whyRecomputed, why a disk entry was rejected.
    std::shared_ptr<const ScatteringTable> get(const ScatteringTableParams& params,
                                               CacheOutcome* outcome = nullptr,
                                               Progress* progress = nullptr,
                                               std::string* whyRecomputed = nullptr);

    // Tables computed (not loaded) by this object so far.
    int computedCount() const { return m_computed; }

private:
    std::filesystem::path m_dir;
    std::mutex m_mutex;
    std::map<std::string, std::shared_ptr<const ScatteringTable>> m_memory;
    int m_computed = 0;
};

}  // namespace dustdome::optics
