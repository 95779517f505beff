// The table cache shared by many farm tasks (docs/farm.md): concurrent creation of one entry.
// Each racer is its own ScatteringTableCache, as each farm task is: flock(2) locks belong to the
// open file description, so two cache objects in one process exclude each other exactly as two
// processes do, and the in-process mutex of one object plays no part.
#include "dustdome/base/atomic_file.h"
#include "dustdome/base/error.h"
#include "dustdome/optics/table_cache.h"
#include "dustdome/testing/scratch.h"

#include <gtest/gtest.h>

#include <fcntl.h>
#include <sys/file.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <filesystem>
#include <latch>
#include <thread>
#include <vector>

namespace dustdome::optics {
namespace {

namespace fs = std::filesystem;
using namespace std::chrono_literals;

// A fresh folder per test (tests/support).
struct Scratch : testing::Scratch {
    explicit Scratch(const std::string& name) : testing::Scratch("optics", name) {}
};

// Big enough that racers overlap (tens of milliseconds), small enough for a unit test.
ScatteringTableParams raceParams() {
    ScatteringTableParams p;
    p.grid = {8, 0.0, 5.0, 16};
    p.photons = 20000;
    return p;
}

bool sameTable(const ScatteringTable& a, const ScatteringTable& b) {
    return std::ranges::equal(a.values(), b.values()) &&
           std::ranges::equal(a.standardErrors(), b.standardErrors()) &&
           a.grid().tauCount == b.grid().tauCount && a.grid().muBins == b.grid().muBins;
}

// Reads the entry whenever it exists until told to stop; counts reads and invalid entries.
struct EntryPoller {
    std::atomic<bool> stop{false};
    std::atomic<int> reads{0}, invalid{0};
    std::thread thread;
    EntryPoller(const fs::path& entry, const std::string& key) {
        thread = std::thread([this, entry, key] {
            while (!stop.load()) {
                std::error_code ec;
                if (!fs::exists(entry, ec)) {
                    std::this_thread::yield();
                    continue;
                }
                std::string bytes;
                try {
                    bytes = readFile(entry);
                } catch (const Error&) {
                    continue;  // renamed away between exists and open: not a partial entry
                }
                ++reads;
                if (!decodeTableEntry(bytes, key)) ++invalid;
            }
        });
    }
    void finish() {
        stop = true;
        thread.join();
    }
};

// Files left in the cache folder other than entries and their lock files (temporaries).
std::vector<std::string> strayFiles(const fs::path& dir) {
    std::vector<std::string> out;
    for (const auto& e : fs::recursive_directory_iterator(dir)) {
        if (!e.is_regular_file()) continue;
        const std::string name = e.path().filename().string();
        const bool entry = name.ends_with(".ddtab"), lock = name.ends_with(".ddtab.lock");
        if (!entry && !lock) out.push_back(name);
    }
    return out;
}

TEST(TableCacheRace, ManyTasksCreatingOneEntryComputeItOnceAndAllGetTheSameTable) {
    const Scratch scratch("race");
    const ScatteringTableParams params = raceParams();
    const ScatteringTable reference = computeScatteringTable(params);
    constexpr int k_racers = 6;
    std::vector<std::unique_ptr<ScatteringTableCache>> caches;
    for (int i = 0; i < k_racers; ++i)
        caches.push_back(std::make_unique<ScatteringTableCache>(scratch.dir));
    EntryPoller poller(caches[0]->entryPath(params), params.cacheKey());
    std::vector<std::shared_ptr<const ScatteringTable>> got(k_racers);
    std::vector<CacheOutcome> outcomes(k_racers);
    std::latch start(k_racers);
    std::vector<std::thread> racers;
    for (int i = 0; i < k_racers; ++i)
        racers.emplace_back([&, i] {
            start.arrive_and_wait();
            got[std::size_t(i)] = caches[std::size_t(i)]->get(params, &outcomes[std::size_t(i)]);
        });
    for (auto& t : racers) t.join();
    poller.finish();

    int computed = 0, loaded = 0, unlocked = 0;
    for (int i = 0; i < k_racers; ++i) {
        computed += caches[std::size_t(i)]->computedCount();
        unlocked += caches[std::size_t(i)]->unlockedCount();
        loaded += outcomes[std::size_t(i)] == CacheOutcome::Loaded;
        ASSERT_TRUE(got[std::size_t(i)]);
        EXPECT_TRUE(sameTable(*got[std::size_t(i)], reference)) << "racer " << i;
    }
    EXPECT_EQ(computed, 1);  // the lock holder; the others waited and loaded its entry
    EXPECT_EQ(loaded, k_racers - 1);
    EXPECT_EQ(unlocked, 0);
    EXPECT_EQ(poller.invalid.load(), 0) << "of " << poller.reads.load() << " reads";
    EXPECT_TRUE(strayFiles(scratch.dir).empty());
}

// Holds an entry's lock as another process computing it would.
struct HeldLock {
    int fd = -1;
    explicit HeldLock(const fs::path& entry) {
        fs::create_directories(entry.parent_path());
        fd = ::open((entry.string() + ".lock").c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0666);
        EXPECT_GE(fd, 0);
        EXPECT_EQ(::flock(fd, LOCK_EX | LOCK_NB), 0);
    }
    void release() {
        if (fd >= 0) ::close(fd);
        fd = -1;
    }
    ~HeldLock() { release(); }
};

TEST(TableCacheRace, AWaiterLoadsTheEntryTheLockHolderWrites) {
    const Scratch scratch("wait");
    const ScatteringTableParams params = raceParams();
    const ScatteringTable reference = computeScatteringTable(params);
    ScatteringTableCache cache(scratch.dir);
    HeldLock holder(cache.entryPath(params));
    CacheOutcome outcome{};
    std::shared_ptr<const ScatteringTable> got;
    std::thread waiter([&] { got = cache.get(params, &outcome); });
    // The "other process" finishes its table while the waiter waits, then lets go.
    std::this_thread::sleep_for(100ms);
    writeFileAtomically(cache.entryPath(params), encodeTableEntry(params.cacheKey(), reference));
    holder.release();
    waiter.join();
    EXPECT_EQ(outcome, CacheOutcome::Loaded);
    EXPECT_EQ(cache.computedCount(), 0);
    EXPECT_EQ(cache.waitedCount(), 1);
    ASSERT_TRUE(got);
    EXPECT_TRUE(sameTable(*got, reference));
}

TEST(TableCacheRace, WhenTheLockIsNotGrantedEveryTaskComputesAndReadersStillSeeWholeEntries) {
    const Scratch scratch("nolock");
    const ScatteringTableParams params = raceParams();
    const ScatteringTable reference = computeScatteringTable(params);
    constexpr int k_racers = 4;
    std::vector<std::unique_ptr<ScatteringTableCache>> caches;
    for (int i = 0; i < k_racers; ++i) {
        caches.push_back(std::make_unique<ScatteringTableCache>(scratch.dir));
        caches.back()->setLockTimeout(20ms);  // a holder that never finishes: give up quickly
    }
    HeldLock stuck(caches[0]->entryPath(params));
    EntryPoller poller(caches[0]->entryPath(params), params.cacheKey());
    std::latch start(k_racers);
    std::vector<std::shared_ptr<const ScatteringTable>> got(k_racers);
    std::vector<std::thread> racers;
    for (int i = 0; i < k_racers; ++i)
        racers.emplace_back([&, i] {
            start.arrive_and_wait();
            got[std::size_t(i)] = caches[std::size_t(i)]->get(params);
        });
    for (auto& t : racers) t.join();
    poller.finish();
    int computed = 0, unlocked = 0;
    for (int i = 0; i < k_racers; ++i) {
        computed += caches[std::size_t(i)]->computedCount();
        unlocked += caches[std::size_t(i)]->unlockedCount();
        EXPECT_TRUE(sameTable(*got[std::size_t(i)], reference)) << "racer " << i;
    }
    // Every racer that found no entry computed its own (duplicates, by design of the fallback);
    // a racer starting after another's rename loads it instead.
    EXPECT_GE(computed, 1);
    EXPECT_LE(computed, k_racers);
    EXPECT_EQ(unlocked, computed);
    EXPECT_EQ(poller.invalid.load(), 0) << "of " << poller.reads.load() << " reads";
    std::string why;
    EXPECT_TRUE(decodeTableEntry(readFile(caches[0]->entryPath(params)), params.cacheKey(), &why))
        << why;
    EXPECT_TRUE(strayFiles(scratch.dir).empty());
}

}  // namespace
}  // namespace dustdome::optics
