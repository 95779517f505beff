#include "dustdome/base/atomic_file.h"
#include "dustdome/base/contained.h"
#include "dustdome/base/error.h"
#include "dustdome/base/generation.h"
#include "dustdome/base/hash.h"
#include "dustdome/base/minimize.h"
#include "dustdome/base/suggest.h"

#include "dustdome/testing/error_of.h"

#include <gtest/gtest.h>
#include <sys/stat.h>

#include <chrono>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <new>
#include <string>
#include <vector>

namespace fs = std::filesystem;
using namespace dustdome;

TEST(SourceLocation, PrintsFileLineColumn) {
    EXPECT_EQ((SourceLocation{"show.yaml", 14, 9}.str()), "show.yaml:14:9");
    EXPECT_EQ((SourceLocation{"show.yaml", 14, 0}.str()), "show.yaml:14");
    EXPECT_EQ((SourceLocation{"", 0, 0}.str()), "<input>");
    const InputError e({"show.yaml", 3, 5}, "bad value");
    EXPECT_STREQ(e.what(), "show.yaml:3:5: error: bad value");
}

TEST(Suggest, FindsTheClosestKey) {
    const std::vector<std::string> keys = {"albedo", "g", "rv", "density"};
    EXPECT_EQ(editDistance("kitten", "sitting"), 3u);
    EXPECT_EQ(closestMatch("albdeo", keys), "albedo");
    EXPECT_EQ(closestMatch("densty", keys), "density");
    EXPECT_EQ(closestMatch("temperature", keys), "");
    EXPECT_EQ(didYouMean("albeo", keys), " (did you mean 'albedo'?)");
    EXPECT_EQ(didYouMean("zzzzzz", keys), "");
}

TEST(StableHash, IsStableAndSeparatesFields) {
    // FNV-1a of the empty input is the offset basis; of "a" a published value.
    EXPECT_EQ(StableHash().hex(), "cbf29ce484222325");
    EXPECT_EQ(StableHash().bytes("a", 1).value(), 0xaf63dc4c8601ec8cull);
    EXPECT_NE(StableHash().add("ab").add("c").value(), StableHash().add("a").add("bc").value());
    EXPECT_EQ(StableHash().add(0.0).value(), StableHash().add(-0.0).value());
    EXPECT_NE(StableHash().add(0.6).value(), StableHash().add(0.60000001).value());
}

class AtomicFileTest : public ::testing::Test {
protected:
    void SetUp() override {
        dir = fs::temp_directory_path() /
              ("dustdome-atomic-" + std::to_string(::testing::UnitTest::GetInstance()->random_seed()) +
               "-" + ::testing::UnitTest::GetInstance()->current_test_info()->name());
        fs::remove_all(dir);
    }
    void TearDown() override { fs::remove_all(dir); }
    fs::path dir;
};

TEST_F(AtomicFileTest, NothingAppearsUnderTheFinalNameBeforeCommit) {
    const fs::path target = dir / "sub" / "frame.0001.exr";
    {
        AtomicFile f(target);
        std::ofstream(f.tempPath()) << "partial";
        EXPECT_TRUE(fs::exists(f.tempPath()));
        EXPECT_FALSE(fs::exists(target));
        // Destroyed without commit: as if the writer threw half-way.
    }
    EXPECT_FALSE(fs::exists(target));
    EXPECT_TRUE(fs::is_empty(dir / "sub")) << "the temporary file must be cleaned up";
}

TEST_F(AtomicFileTest, CommitReplacesAtomically) {
    const fs::path target = dir / "table.bin";
    writeFileAtomically(target, "first");
    writeFileAtomically(target, "second");
    EXPECT_EQ(readFile(target), "second");
    EXPECT_EQ(std::distance(fs::directory_iterator(dir), fs::directory_iterator{}), 1);
}

TEST_F(AtomicFileTest, ReadingAMissingFileNamesIt) {
    try {
        readFile(dir / "missing.bin");
        FAIL() << "expected an error";
    } catch (const Error& e) {
        EXPECT_NE(std::string(e.what()).find("missing.bin"), std::string::npos) << e.what();
    }
}

// ---- issue 18: hostile input ----

TEST(InputError, IsAlwaysOneLine) {
    // A YAML block scalar quoted in a message put raw newlines into it: every line of a tool's
    // errors must start with its own file:line:col.
    const InputError e({"show.yaml", 5, 8}, "'show.fps' must be a number, not '24\n25\n'");
    EXPECT_STREQ(e.what(), "show.yaml:5:8: error: 'show.fps' must be a number, not '24\\n25\\n'");
    EXPECT_EQ((SourceLocation{"a\tb.yaml", 1, 2}.str()), "a\\tb.yaml:1:2");
    EXPECT_EQ(printable(std::string("x\x01y\x7f\r", 5)), "x\\x01y\\x7f\\r");
    EXPECT_EQ(printable("plain ü"), "plain ü");
}

TEST_F(AtomicFileTest, ReadingRefusesWhatIsNotARegularFile) {
    // A FIFO blocked the reader for ever; /dev/zero was read until allocation failed.
    fs::create_directories(dir);
    const fs::path fifo = dir / "entry.fifo";
    ASSERT_EQ(::mkfifo(fifo.c_str(), 0600), 0);
    EXPECT_EQ(dustdome::testing::errorOf([&] { readFile(fifo); }),
              "cannot read '" + fifo.string() + "': it is a FIFO, not a regular file");
    EXPECT_EQ(dustdome::testing::errorOf([&] { readFile("/dev/zero"); }),
              "cannot read '/dev/zero': it is a character device, not a regular file");
    const fs::path link = dir / "zero.link";
    fs::create_symlink("/dev/zero", link);
    EXPECT_EQ(dustdome::testing::errorOf([&] { readFile(link); }),
              "cannot read '" + link.string() + "': it is a character device, not a regular file");
    EXPECT_EQ(dustdome::testing::errorOf([&] { readFile(dir); }),
              "cannot read '" + dir.string() + "': it is a directory, not a regular file");
    writeFileAtomically(dir / "big.bin", std::string(100, 'x'));
    EXPECT_EQ(dustdome::testing::errorOf([&] { readFile(dir / "big.bin", 99); }),
              "cannot read '" + (dir / "big.bin").string() +
                  "': it is 100 bytes, more than the 99 allowed here");
    EXPECT_EQ(readFile(dir / "big.bin", 100), std::string(100, 'x'));
}

TEST(AtomicTemporary, NamesItsTargetAndWriter) {
    long pid = 0;
    EXPECT_EQ(atomicTemporaryTarget("frame.00001.exr.tmp-4242-7", &pid), "frame.00001.exr");
    EXPECT_EQ(pid, 4242);
    EXPECT_EQ(atomicTemporaryTarget("a.tmp-1-2.tmp-3-4"), "a.tmp-1-2");
    for (const char* other : {"frame.00001.exr", ".tmp-1-2", "x.tmp-", "x.tmp-12", "x.tmp-1-",
                              "x.tmp--2", "x.tmp-a-2", "x.tmp-1-2b"})
        EXPECT_EQ(atomicTemporaryTarget(other), std::nullopt) << other;
}

TEST_F(AtomicFileTest, AFileLockExcludesASecondHolder) {
    fs::create_directories(dir);
    const FileLock first(dir / "x.lock", std::chrono::milliseconds(0));
    ASSERT_TRUE(first.held());
    const FileLock second(dir / "x.lock", std::chrono::milliseconds(20));
    EXPECT_FALSE(second.held());
    EXPECT_TRUE(second.waited());
    EXPECT_FALSE(second.unsupported());
}

TEST(ContainedTask, ACrashInTheChildIsReportedNotShared) {
    ContainedTask crash([](int) -> int { std::abort(); }, 0);
    char c = 0;
    EXPECT_FALSE(crash.read(&c, 1));
    EXPECT_EQ(crash.wait(), "was killed by signal 6 (Aborted)");

    ContainedTask ok(
        [](int fd) {
            const char msg[] = "hello";
            return writeAll(fd, msg, 5) ? 0 : 1;
        },
        0);
    char buf[5];
    ASSERT_TRUE(ok.read(buf, 5));
    EXPECT_EQ(std::string(buf, 5), "hello");
    EXPECT_EQ(ok.wait(), "");

    ContainedTask status([](int) { return 3; }, 0);
    EXPECT_EQ(status.wait(), "exited with status 3");
}

#if !defined(__SANITIZE_ADDRESS__)
TEST(ContainedTask, TheMemoryLimitTurnsAnAllocationBombIntoBadAlloc) {
    // Not under AddressSanitizer, whose shadow memory needs the address space (contained.h).
    ContainedTask bomb(
        [](int fd) {
            try {
                std::vector<char> big(std::size_t{1} << 33);  // 8 GiB
                big[big.size() - 1] = 1;
                return writeAll(fd, "allocated", 9) ? 0 : 1;
            } catch (const std::bad_alloc&) {
                return writeAll(fd, "bad_alloc", 9) ? 0 : 1;
            }
        },
        std::uint64_t{256} << 20);
    char buf[9];
    ASSERT_TRUE(bomb.read(buf, 9));
    EXPECT_EQ(std::string(buf, 9), "bad_alloc");
    EXPECT_EQ(bomb.wait(), "");
}
#endif

TEST(Generation, EveryObjectCopyAndAssignmentGetsANewNumber) {
    struct Holder {
        int content = 0;
        Generation generation;
    };
    Holder a;
    const std::uint64_t first = a.generation.value();
    EXPECT_NE(first, 0u);
    Holder b = a;  // a copy may be changed apart from its original
    EXPECT_NE(b.generation.value(), first);
    Holder c;
    c = a;
    EXPECT_NE(c.generation.value(), first);
    EXPECT_NE(c.generation.value(), b.generation.value());
    EXPECT_EQ(a.generation.value(), first);  // the source keeps its number
    a.generation.bump();
    EXPECT_NE(a.generation.value(), first);
    // An object built where a destroyed one lived (the address reused) is new as well.
    alignas(Holder) unsigned char storage[sizeof(Holder)];
    Holder* p = new (storage) Holder;
    const std::uint64_t before = p->generation.value();
    p->~Holder();
    p = new (storage) Holder;
    EXPECT_NE(p->generation.value(), before);
    p->~Holder();
}

TEST(GoldenSection, FindsTheMinimumOfAUnimodalFunctionToTheTolerance) {
    int evaluations = 0;
    const auto f = [&](double x) {
        ++evaluations;
        return (x - 0.3) * (x - 0.3);
    };
    const double x = dustdome::goldenSectionMinimum(f, 0.0, 1.0, 1e-9);
    EXPECT_NEAR(x, 0.3, 1e-9);
    // The bracket shrinks by 1/φ per evaluation: 2 + ceil(log(1e9) / log(φ)) evaluations.
    EXPECT_EQ(evaluations, 2 + int(std::ceil(std::log(1e9) / std::log(0.5 * (1 + std::sqrt(5.0))))));
    // A minimum at the bracket's end is found there.
    EXPECT_NEAR(dustdome::goldenSectionMinimum([](double v) { return v; }, 2.0, 3.0, 1e-6), 2.0, 1e-6);
}
