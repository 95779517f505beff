// The table cache: hits, corrupt and truncated entries, foreign keys; the animated-parameter
// lattice; the EXR and SVG outputs.
#include "dustdome/optics/table_cache.h"
#include "dustdome/base/atomic_file.h"
#include "dustdome/base/error.h"
#include "dustdome/image/exr.h"
#include "dustdome/optics/animated_tables.h"
#include "dustdome/optics/table_io.h"
#include "dustdome/testing/scratch.h"

#include <gtest/gtest.h>

#include <sys/stat.h>
#include <unistd.h>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <functional>
#include <string>

namespace dustdome::optics {
namespace {

namespace fs = std::filesystem;

// A fresh folder per test (tests/support).
struct Scratch : testing::Scratch {
    explicit Scratch(const std::string& name) : testing::Scratch("optics", name) {}
};

ScatteringTableParams smallParams() {
    ScatteringTableParams p;
    p.grid = {6, 0.0, 5.0, 12};
    p.photons = 2000;
    return p;
}

void expectSameTable(const ScatteringTable& a, const ScatteringTable& b) {
    ASSERT_EQ(a.values().size(), b.values().size());
    for (std::size_t i = 0; i < a.values().size(); ++i) {
        ASSERT_EQ(a.values()[i], b.values()[i]) << i;
        ASSERT_EQ(a.standardErrors()[i], b.standardErrors()[i]) << i;
    }
    EXPECT_EQ(a.grid().tauCount, b.grid().tauCount);
    EXPECT_EQ(a.grid().tauMax, b.grid().tauMax);
}

// A fresh cache over `dir` finds the entry bad for `why`, recomputes the table and gets
// `reference`.
void expectRecomputed(const fs::path& dir, const ScatteringTableParams& params,
                      const ScatteringTable& reference, const std::string& name,
                      const std::string& why) {
    ScatteringTableCache cache(dir);
    CacheOutcome o{};
    std::string found;
    const auto t = cache.get(params, &o, nullptr, &found);
    EXPECT_EQ(o, CacheOutcome::Recomputed) << name;
    EXPECT_EQ(found, why) << name;
    expectSameTable(*t, reference);
}

TEST(TableCache, ComputesOnceThenLoads) {
    const Scratch scratch("hit");
    const fs::path& dir = scratch.dir;
    const auto params = smallParams();
    CacheOutcome o{};
    std::shared_ptr<const ScatteringTable> first;
    {
        ScatteringTableCache cache(dir);
        first = cache.get(params, &o);
        EXPECT_EQ(o, CacheOutcome::Computed);
        EXPECT_TRUE(fs::exists(cache.entryPath(params)));
        cache.get(params, &o);
        EXPECT_EQ(o, CacheOutcome::Memory);
        EXPECT_EQ(cache.computedCount(), 1);
    }
    ScatteringTableCache again(dir);  // a new process, as it were
    const auto loaded = again.get(params, &o);
    EXPECT_EQ(o, CacheOutcome::Loaded);
    EXPECT_EQ(again.computedCount(), 0);
    expectSameTable(*first, *loaded);
    expectSameTable(*loaded, computeScatteringTable(params));
}

TEST(TableCache, CorruptTruncatedOrForeignEntriesAreRecomputed) {
    const Scratch scratch("corrupt");
    const fs::path& dir = scratch.dir;
    const auto params = smallParams();
    const ScatteringTable reference = computeScatteringTable(params);
    ScatteringTableCache writer(dir);
    writer.get(params);
    const fs::path entry = writer.entryPath(params);
    const std::string good = readFile(entry);

    struct Damage {
        const char* name;
        std::string bytes;
        const char* why;
    };
    std::string flipped = good;
    flipped[good.size() / 2] ^= 0x10;  // one bit in the data
    std::string flippedKey = good;
    flippedKey[20] ^= 0x01;  // inside the key text
    std::string badMagic = good;
    badMagic[0] = 'X';
    ScatteringTableParams other = params;
    other.seed = 99;
    const std::string foreign = encodeTableEntry(other.cacheKey(), reference);
    const Damage cases[] = {
        {"bit flip", flipped, "checksum mismatch (corrupt)"},
        {"truncated", good.substr(0, good.size() - 100),
         "file size does not match its header (truncated?)"},
        {"truncated header", good.substr(0, 10), "truncated header"},
        {"empty", "", "not a dustdome scattering table"},
        {"bad magic", badMagic, "not a dustdome scattering table"},
        {"key flipped", flippedKey, "entry is for another key"},
        {"other key", foreign, "entry is for another key"},
        {"extra bytes", good + "x", "file size does not match its header (truncated?)"},
    };
    for (const Damage& d : cases) {
        writeFileAtomically(entry, d.bytes);
        expectRecomputed(dir, params, reference, d.name, d.why);
        // ... and the entry was rewritten whole.
        EXPECT_EQ(readFile(entry), good) << d.name;
    }
}

TEST(TableCache, EntriesThatAreNotRegularFilesAreReplacedNotRead) {
    // Issue 18: a FIFO in place of an entry hung the render; a symbolic link to /dev/zero was
    // read until allocation failed. Both are bad entries: recomputed and replaced.
    const Scratch scratch("special");
    const auto params = smallParams();
    const ScatteringTable reference = computeScatteringTable(params);
    const fs::path entry = ScatteringTableCache(scratch.dir).entryPath(params);
    fs::create_directories(entry.parent_path());
    const struct {
        const char* name;
        std::function<void()> make;
        std::string why;
    } cases[] = {
        {"fifo", [&] { ASSERT_EQ(::mkfifo(entry.c_str(), 0600), 0); },
         "cannot read '" + entry.string() + "': it is a FIFO, not a regular file"},
        {"link to /dev/zero", [&] { fs::create_symlink("/dev/zero", entry); },
         "cannot read '" + entry.string() + "': it is a character device, not a regular file"},
    };
    for (const auto& c : cases) {
        fs::remove(entry);
        c.make();
        expectRecomputed(scratch.dir, params, reference, c.name, c.why);
        EXPECT_TRUE(fs::is_regular_file(fs::symlink_status(entry))) << c.name;
    }
}

TEST(TableCache, EncodeDecodeRoundTrip) {
    const auto params = smallParams();
    const ScatteringTable t = computeScatteringTable(params);
    const std::string bytes = encodeTableEntry(params.cacheKey(), t);
    std::string why;
    const auto back = decodeTableEntry(bytes, params.cacheKey(), &why);
    ASSERT_TRUE(back) << why;
    expectSameTable(*back, t);
    EXPECT_EQ(back->grid().tauMin, 0.0);
    EXPECT_EQ(back->grid().muBins, 12);
    // Every truncation is detected.
    for (std::size_t n = 0; n < bytes.size(); n += 97)
        EXPECT_FALSE(decodeTableEntry(bytes.substr(0, n), params.cacheKey())) << n;
}

TEST(TableCache, DistinctInputsHaveDistinctEntries) {
    const Scratch scratch("keys");
    const fs::path& dir = scratch.dir;
    ScatteringTableCache cache(dir);
    auto a = smallParams(), b = smallParams();
    b.albedo = 0.7;
    EXPECT_NE(cache.entryPath(a), cache.entryPath(b));
    cache.get(a);
    CacheOutcome o{};
    cache.get(b, &o);
    EXPECT_EQ(o, CacheOutcome::Computed);
    EXPECT_EQ(cache.computedCount(), 2);
}

TEST(TableCache, DefaultDirectoryFollowsTheEnvironment) {
    const char* saved = std::getenv("DUSTDOME_CACHE_DIR");
    const std::string savedValue = saved ? saved : "";
    ::setenv("DUSTDOME_CACHE_DIR", "/tmp/dd-cache-test", 1);
    EXPECT_EQ(defaultCacheDirectory(), fs::path("/tmp/dd-cache-test"));
    ::unsetenv("DUSTDOME_CACHE_DIR");
    const char* xdg = std::getenv("XDG_CACHE_HOME");
    const std::string xdgValue = xdg ? xdg : "";
    ::setenv("XDG_CACHE_HOME", "/tmp/xdg", 1);
    EXPECT_EQ(defaultCacheDirectory(), fs::path("/tmp/xdg/dustdome"));
    if (xdg)
        ::setenv("XDG_CACHE_HOME", xdgValue.c_str(), 1);
    else
        ::unsetenv("XDG_CACHE_HOME");
    if (saved) ::setenv("DUSTDOME_CACHE_DIR", savedValue.c_str(), 1);
}

TEST(AnimatedTables, InterpolatesBetweenCachedLatticeTables) {
    const Scratch scratch("animated");
    const fs::path& dir = scratch.dir;
    ScatteringTableCache cache(dir);
    ScatteringTableParams base = smallParams();
    AnimatedScatteringTables tables(cache, base, {0.1, 0.1});
    // (0.65, 0.55): the four lattice tables a ∈ {0.6, 0.7}, g ∈ {0.5, 0.6}, weights 1/4.
    const auto corners = tables.corners(0.65, 0.55);
    ASSERT_EQ(corners.size(), 4u);
    double sum = 0.0;
    for (const auto& c : corners) {
        EXPECT_NEAR(c.weight, 0.25, 1e-9);
        sum += c.weight;
    }
    EXPECT_NEAR(sum, 1.0, 1e-12);
    const ScatteringTable mid = tables.tableAt(0.65, 0.55);
    EXPECT_EQ(cache.computedCount(), 4);
    // It is the bilinear combination of the corner tables.
    auto corner = [&](double a, double g) {
        ScatteringTableParams p = base;
        p.albedo = a;
        p.phase = std::make_shared<HenyeyGreenstein>(g);
        return cache.get(p);
    };
    const auto t00 = corner(0.6, 0.5), t10 = corner(0.7, 0.5), t01 = corner(0.6, 0.6),
               t11 = corner(0.7, 0.6);
    EXPECT_EQ(cache.computedCount(), 4);  // all four were already there
    for (std::size_t i = 0; i < mid.values().size(); ++i) {
        const double expected = 0.25 * (double(t00->values()[i]) + double(t10->values()[i]) +
                                        double(t01->values()[i]) + double(t11->values()[i]));
        EXPECT_NEAR(double(mid.values()[i]), expected, 1e-6 * expected + 1e-12) << i;
    }
    // Animating within the same cell computes nothing new; a frame per value is cheap.
    for (double a = 0.61; a < 0.7; a += 0.01) tables.tableAt(a, 0.57);
    EXPECT_EQ(cache.computedCount(), 4);
    // A lattice point is the lattice table itself.
    const ScatteringTable exact = tables.tableAt(0.6, 0.5);
    expectSameTable(exact, *t00);
    // Beyond the lattice in g: that g's own table.
    EXPECT_EQ(tables.corners(0.6, 0.97).size(), 1u);
    EXPECT_EQ(tables.corners(0.6, 0.97)[0].g, 0.97);
    EXPECT_THROW(tables.tableAt(1.2, 0.5), Error);
    EXPECT_THROW(tables.tableAt(0.5, 1.0), Error);
}

TEST(AnimatedTables, TabulatedPhaseInterpolatesAlbedoOnly) {
    const Scratch scratch("animated-tab");
    const fs::path& dir = scratch.dir;
    ScatteringTableCache cache(dir);
    ScatteringTableParams base = smallParams();
    base.phase = std::make_shared<TabulatedPhaseFunction>(std::vector<double>{-1.0, 0.0, 1.0},
                                                          std::vector<double>{1.0, 1.0, 3.0});
    AnimatedScatteringTables tables(cache, base, {0.25, 0.1});
    const auto c = tables.corners(0.6, 0.123);
    ASSERT_EQ(c.size(), 2u);
    EXPECT_EQ(c[0].albedo, 0.5);
    EXPECT_EQ(c[1].albedo, 0.75);
    EXPECT_NEAR(c[0].weight, 0.6, 1e-12);
    EXPECT_NEAR(c[1].weight, 0.4, 1e-12);
}

TEST(TableOutput, ExrHasTheTableAndItsAttributes) {
    const Scratch scratch("exr");
    const fs::path& dir = scratch.dir;
    auto params = smallParams();
    const ScatteringTable t = computeScatteringTable(params);
    writeScatteringTableExr(dir / "table.exr", t, params);
    image::ExrAttributes attrs;
    const image::Image img = image::readExr(dir / "table.exr", &attrs);
    EXPECT_EQ(img.width, 12);  // μ bins
    EXPECT_EQ(img.height, 6);  // τ rows
    ASSERT_EQ(img.channels, std::vector<std::string>{"S"});
    for (int r = 0; r < 6; ++r)
        for (int k = 0; k < 12; ++k)
            EXPECT_EQ(double(img.at(k, r, 0)), t.value(r, k));  // 32-bit float
    EXPECT_FLOAT_EQ(attrs.floats.at("albedo"), 0.6f);
    EXPECT_FLOAT_EQ(attrs.floats.at("g"), 0.6f);
    EXPECT_FLOAT_EQ(attrs.floats.at("tau_min"), 0.0f);
    EXPECT_FLOAT_EQ(attrs.floats.at("tau_max"), 5.0f);
    EXPECT_FLOAT_EQ(attrs.floats.at("photons"), 2000.0f);
    EXPECT_EQ(attrs.strings.at("cache_key"), params.cacheKey());
}

TEST(TableOutput, SvgPlotHasOneCurvePerTau) {
    ScatteringTableParams params;
    params.grid = {21, 0.0, 10.0, 36};
    params.photons = 500;
    const ScatteringTable t = computeScatteringTable(params);
    const auto taus = defaultPlotTaus(params.grid);
    EXPECT_EQ(taus, (std::vector<double>{0.1, 0.5, 1.0, 2.0, 5.0, 10.0}));
    const std::string svg = scatteringPlotSvg(t, params, taus);
    EXPECT_EQ(svg.rfind("<svg", 0), 0u);
    std::size_t curves = 0;
    for (std::size_t pos = 0; (pos = svg.find("<polyline", pos)) != std::string::npos; ++pos)
        ++curves;
    EXPECT_EQ(curves, taus.size());
    EXPECT_NE(svg.find("τ_sct = 10"), std::string::npos);
    EXPECT_NE(svg.find("</svg>"), std::string::npos);
}

}  // namespace
}  // namespace dustdome::optics
