#pragma once
// On-disk cache of scattering tables, so that a show never recomputes a table it has used
// before. An entry is named by a hash of the table's full key (ScatteringTableParams::cacheKey:
// every input and the code versions) and stores the full key, checked on load against hash
// collisions. A missing, truncated, corrupt (checksum) or foreign entry is recomputed and
// rewritten, never used.
//
// Shared by many processes (render-farm tasks on a shared file system, docs/farm.md): entries are
// written to a temporary name and renamed (base/atomic_file.h), so a reader never sees a partial
// entry; a process about to compute an entry first takes an exclusive flock(2) on
// "<entry>.lock", then looks again, so that tasks starting together compute a new table once and
// the others load it. Locks are released by the kernel when their process dies (no stale locks).
// Where the file system refuses locks, or the wait exceeds lockTimeout(), the process computes the
// entry itself: a duplicate computation, never a broken entry.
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

#include <chrono>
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
    // Entries this object loaded after waiting for another process (or object) computing them.
    int waitedCount() const { return m_waited; }
    // Entries computed without the entry lock (the file system refused it, or the wait timed out).
    int unlockedCount() const { return m_unlocked; }

    // How long get() waits for another process computing the same entry before computing it
    // itself. Default 30 minutes: a final-quality table takes minutes on a busy node.
    void setLockTimeout(std::chrono::milliseconds timeout) { m_lockTimeout = timeout; }
    std::chrono::milliseconds lockTimeout() const { return m_lockTimeout; }

private:
    std::filesystem::path m_dir;
    std::mutex m_mutex;
    std::map<std::string, std::shared_ptr<const ScatteringTable>> m_memory;
    int m_computed = 0;
    int m_waited = 0;
    int m_unlocked = 0;
    std::chrono::milliseconds m_lockTimeout{30 * 60 * 1000};
};

}  // namespace dustdome::optics
