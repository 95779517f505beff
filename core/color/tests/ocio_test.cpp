#include "dustdome/base/error.h"
#include "dustdome/color/ocio.h"

#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>

using namespace dustdome;

TEST(Ocio, VersionIsTwoPointOneOrLater) {
    const std::string v = color::ocioVersion();
    ASSERT_GE(v.size(), 3u);
    EXPECT_TRUE(v.rfind("2.", 0) == 0) << v;
}

TEST(Ocio, RawConfigWithoutEnvironment) {
    unsetenv("OCIO");
    const color::ConfigDescription d = color::activeConfig();
    EXPECT_EQ(d.source, "raw");
    EXPECT_GE(d.colorSpaces, 1);
}

TEST(Ocio, BrokenConfigNamedByOcioIsAClearError) {
    const auto file = std::filesystem::temp_directory_path() / "dustdome-broken.ocio";
    std::ofstream(file) << "ocio_profile_version: 2\nroles: [\n";
    setenv("OCIO", file.c_str(), 1);
    try {
        color::activeConfig();
        FAIL() << "a broken config must not load";
    } catch (const Error& e) {
        const std::string msg = e.what();
        EXPECT_EQ(msg.rfind("cannot load the OpenColorIO config '" + file.string() + "' named by $OCIO: ", 0), 0u) << msg;
    }
    unsetenv("OCIO");
    std::filesystem::remove(file);
}
