#include "dustdome/base/atomic_file.h"
#include "dustdome/base/error.h"
#include "dustdome/base/generation.h"
#include "dustdome/base/hash.h"
#include "dustdome/base/suggest.h"

#include <gtest/gtest.h>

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
