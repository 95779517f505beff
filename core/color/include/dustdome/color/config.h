#pragma once
// An OpenColorIO config chosen for a render: dustdome's built-in one, $OCIO, or a file given on
// the command line (--ocio FILE). Copies share the loaded config; it is immutable and safe to use
// from several threads.
#include <filesystem>
#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace dustdome::color {

// The renderer's channels: the Johnson B, V and R bands are the blue, green and red channels of
// scene-linear Rec.709 primaries with a D65 white (DESIGN.md "Channels"; docs/color.md). This is
// the name of that space in the built-in config and in the Academy's ACES CG/studio configs.
inline constexpr std::string_view k_workingSpace = "Linear Rec.709 (sRGB)";
// Scene-linear delivery space of EXR frames unless a show or the command line chooses another.
inline constexpr std::string_view k_defaultExrSpace = "ACES2065-1";

enum class ConfigOrigin { Builtin, Environment, File };

class ColorConfig {
public:
    // dustdome's built-in config (core/color/config/dustdome.ocio, embedded at build time).
    static ColorConfig builtin();
    // A studio's config from a file (--ocio FILE). Throws dustdome::Error "cannot load the
    // OpenColorIO config 'FILE' given by --ocio: REASON".
    static ColorConfig fromFile(const std::filesystem::path& file);
    // --ocio FILE when given, else $OCIO when set and not empty (errors say "named by $OCIO"),
    // else the built-in config.
    static ColorConfig select(
        const std::optional<std::filesystem::path>& ocioOption = std::nullopt);

    ConfigOrigin origin() const;
    // The config file; empty for the built-in config.
    const std::filesystem::path& path() const;
    // "built-in config", "config 'FILE' named by $OCIO", "config 'FILE' given by --ocio": for
    // error messages.
    std::string describe() const;
    std::string name() const;

    std::vector<std::string> colorSpaces() const;
    std::vector<std::string> displays() const;
    std::vector<std::string> views(const std::string& display) const;
    std::string defaultDisplay() const;
    std::string defaultView(const std::string& display) const;

    // The canonical name of a colour space given by name, alias or role. Throws dustdome::Error
    // "the OCIO <describe()> has no color space 'X' for <purpose>" when there is none.
    std::string colorSpace(std::string_view nameAliasOrRole, std::string_view purpose) const;
    // Whether a colour space is display-referred or data (neither can hold scene-linear frames).
    bool isSceneReferredColor(const std::string& canonicalName) const;

    struct Impl;
    const Impl& impl() const { return *m_impl; }

private:
    explicit ColorConfig(std::shared_ptr<const Impl> impl) : m_impl(std::move(impl)) {}
    std::shared_ptr<const Impl> m_impl;
};

// The text of the built-in config, as embedded from core/color/config/dustdome.ocio.
std::string_view builtinConfigText();

}  // namespace dustdome::color
