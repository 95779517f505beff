// Every tests/data/bad/NAME.yaml must fail to load with exactly the message in NAME.err
// (OpenSpace keeps its profile error cases this way; STYLE.md).
#include "dustdome/base/atomic_file.h"
#include "dustdome/timeline/show.h"

#include <filesystem>

#include <gtest/gtest.h>

namespace dustdome::timeline {
namespace {

const std::filesystem::path k_dir = "timeline/tests/data/bad";

std::string trimmed(std::string s) {
    while (!s.empty() && (s.back() == '\n' || s.back() == '\r')) s.pop_back();
    return s;
}

TEST(BadInput, EveryFixtureYieldsItsExactError) {
    int count = 0;
    for (const auto& entry : std::filesystem::directory_iterator(k_dir)) {
        if (entry.path().extension() != ".yaml") continue;
        ++count;
        std::filesystem::path expectedFile = entry.path();
        expectedFile.replace_extension(".err");
        ASSERT_TRUE(std::filesystem::exists(expectedFile)) << expectedFile << " is missing";
        const std::string expected = trimmed(readFile(expectedFile));
        std::string actual = "(loaded without error)";
        try {
            Show::load(entry.path().generic_string());
        } catch (const ShowError& e) {
            actual = e.what();
        }
        EXPECT_EQ(actual, expected) << entry.path();
    }
    EXPECT_GE(count, 25);
}

TEST(BadInput, EveryExpectedMessageHasItsFixture) {
    for (const auto& entry : std::filesystem::directory_iterator(k_dir)) {
        if (entry.path().extension() != ".err") continue;
        std::filesystem::path yaml = entry.path();
        yaml.replace_extension(".yaml");
        EXPECT_TRUE(std::filesystem::exists(yaml)) << yaml << " is missing";
    }
}

TEST(BadInput, YamlSyntaxErrorHasALocation) {
    try {
        Show::parse("show: {name: t\nduration: 1\n", "s.yaml", ".");
        FAIL();
    } catch (const ShowError& e) {
        EXPECT_EQ(e.where().file, "s.yaml");
        EXPECT_GT(e.where().line, 0);
    }
}

}  // namespace
}  // namespace dustdome::timeline
