#include "dustdome/color/ocio.h"
#include "dustdome/base/error.h"
#include "dustdome/color/config.h"

#include "dustdome/testing/error_of.h"

#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>

using namespace dustdome;

namespace {
using dustdome::testing::errorOf;
const std::filesystem::path k_shipped =
    std::filesystem::path(DUSTDOME_SOURCE_DIR) / "core/color/config/dustdome.ocio";
}  // namespace

TEST(Ocio, VersionIsTwoPointOneOrLater) {
    const std::string v = color::ocioVersion();
    ASSERT_GE(v.size(), 3u);
    EXPECT_TRUE(v.rfind("2.", 0) == 0) << v;
}

TEST(Ocio, BuiltinConfigWithoutEnvironment) {
    unsetenv("OCIO");
    const color::ConfigDescription d = color::activeConfig();
    EXPECT_EQ(d.source, "built-in");
    EXPECT_EQ(d.path, "");
    EXPECT_EQ(d.name, "dustdome-builtin-1");
    EXPECT_EQ(d.colorSpaces, 9);  // 3 display-referred + 6 scene-referred (config/dustdome.ocio)
    EXPECT_EQ(d.displays, 2);
}

TEST(Ocio, EmbeddedConfigIsTheShippedFile) {
    std::ifstream in(k_shipped, std::ios::binary);
    const std::string file((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    ASSERT_FALSE(file.empty());
    EXPECT_EQ(color::builtinConfigText(), file);
}

TEST(Ocio, BuiltinConfigHasTheSpacesDisplaysAndViews) {
    const color::ColorConfig c = color::ColorConfig::builtin();
    EXPECT_EQ(c.origin(), color::ConfigOrigin::Builtin);
    EXPECT_EQ(c.colorSpace("scene_linear", "test"), std::string(color::k_workingSpace));
    EXPECT_EQ(c.colorSpace("aces_interchange", "test"), "ACES2065-1");
    EXPECT_EQ(c.colorSpace("lin_ap1", "test"), "ACEScg") << "aliases resolve";
    EXPECT_EQ(c.defaultDisplay(), "sRGB - Display");
    EXPECT_EQ(c.defaultView("sRGB - Display"), "ACES 1.0 - SDR Video");
    EXPECT_EQ(c.displays(),
              (std::vector<std::string>{"sRGB - Display", "Rec.1886 Rec.709 - Display"}));
    EXPECT_EQ(c.views("Rec.1886 Rec.709 - Display"),
              (std::vector<std::string>{"ACES 1.0 - SDR Video", "Un-tone-mapped", "Raw"}));
    EXPECT_TRUE(c.isSceneReferredColor("ACEScg"));
    EXPECT_FALSE(c.isSceneReferredColor("sRGB - Display"));
    EXPECT_FALSE(c.isSceneReferredColor("Raw"));
}

TEST(Ocio, UnknownColorSpaceNamesTheConfigAndPurpose) {
    EXPECT_EQ(
        errorOf([] { color::ColorConfig::builtin().colorSpace("ACES 2065", "the EXR frames"); }),
        "the OCIO built-in config has no color space 'ACES 2065' for the EXR frames (did you "
              "mean 'ACES2065-1'?) (color "
        "spaces: 'CIE-XYZ-D65', 'sRGB - Display', 'Rec.1886 Rec.709 - Display', 'ACES2065-1', "
        "'ACEScg', 'ACEScct', 'Linear Rec.709 (sRGB)', 'sRGB - Texture', 'Raw')");
}

TEST(Ocio, BrokenConfigNamedByOcioIsAClearError) {
    const auto file = std::filesystem::temp_directory_path() / "dustdome-broken.ocio";
    std::ofstream(file) << "ocio_profile_version: 2\nroles: [\n";
    setenv("OCIO", file.c_str(), 1);
    const std::string msg = errorOf([] { color::activeConfig(); });
    EXPECT_EQ(
        msg.rfind("cannot load the OpenColorIO config '" + file.string() + "' named by $OCIO: ", 0),
        0u)
        << msg;
    unsetenv("OCIO");
    std::filesystem::remove(file);
}

TEST(Ocio, OcioOptionWinsOverTheEnvironment) {
    setenv("OCIO", "/nonexistent/studio.ocio", 1);
    const color::ConfigDescription d = color::activeConfig(k_shipped);
    EXPECT_EQ(d.source, "--ocio");
    EXPECT_EQ(d.path, k_shipped.string());
    EXPECT_EQ(d.name, "dustdome-builtin-1");
    EXPECT_EQ(errorOf([] { color::ColorConfig::select(); }),
              "cannot load the OpenColorIO config '/nonexistent/studio.ocio' named by $OCIO: no "
              "such file");
    unsetenv("OCIO");
    EXPECT_EQ(errorOf([] { color::ColorConfig::fromFile("/nonexistent/studio.ocio"); }),
              "cannot load the OpenColorIO config '/nonexistent/studio.ocio' given by --ocio: no "
              "such file");
}

TEST(Ocio, ConfigThatFailsValidationIsRejected) {
    // Parses, but a role names a colour space that does not exist: Config::validate() refuses it.
    const auto file = std::filesystem::temp_directory_path() / "dustdome-invalid.ocio";
    std::ofstream(file) << "ocio_profile_version: 2\nroles:\n  default: nothing\n"
                           "colorspaces:\n  - !<ColorSpace> {name: lin}\n";
    const std::string msg = errorOf([&] { color::ColorConfig::fromFile(file); });
    EXPECT_EQ(
        msg.rfind("cannot load the OpenColorIO config '" + file.string() + "' given by --ocio: ",
                  0),
        0u)
        << msg;
    std::filesystem::remove(file);
}
