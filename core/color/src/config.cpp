#include "dustdome/color/config.h"

#include "dustdome/base/check.h"
#include "dustdome/base/embedded_file.h"

#include "config_impl.h"
#include "dustdome/base/error.h"
#include "dustdome/base/suggest.h"

#include <cstdlib>
#include <sstream>

namespace OCIO = OCIO_NAMESPACE;

namespace dustdome::color_config {
std::span<const EmbeddedFile> embeddedFiles();
}

namespace dustdome::color {

namespace detail {
// config/dustdome.ocio, embedded by dustdome_embed_files (cmake/EmbedFiles.cmake).
const EmbeddedFile& builtinConfigFile() {
    const EmbeddedFile* f = findEmbeddedFile(color_config::embeddedFiles(), "dustdome.ocio");
    DD_CHECK(f != nullptr);
    return *f;
}
std::string_view builtinConfigText() { return builtinConfigFile().source; }
std::string_view builtinConfigSourcePath() { return builtinConfigFile().path; }
}  // namespace detail

std::string_view builtinConfigText() {
    return detail::builtinConfigText();
}

namespace {
std::string joined(const std::vector<std::string>& names) {
    std::string s;
    for (const std::string& n : names) s += (s.empty() ? "'" : ", '") + n + "'";
    return s;
}

ColorConfig::Impl loadFile(const std::filesystem::path& file, ConfigOrigin origin) {
    const std::string by =
        origin == ConfigOrigin::Environment ? "named by $OCIO" : "given by --ocio";
    const std::string prefix =
        "cannot load the OpenColorIO config '" + file.string() + "' " + by + ": ";
    if (!std::filesystem::exists(file)) throw Error(prefix + "no such file");
    ColorConfig::Impl impl;
    impl.origin = origin;
    impl.path = file;
    try {
        impl.config = OCIO::Config::CreateFromFile(file.c_str());
        impl.config->validate();
    } catch (const OCIO::Exception& e) {
        throw Error(prefix + e.what());
    }
    return impl;
}
}  // namespace

ColorConfig ColorConfig::builtin() {
    // Parsed once: the text is fixed at build time and the test suite validates it.
    static const std::shared_ptr<const Impl> s_builtin = [] {
        auto impl = std::make_shared<Impl>();
        std::istringstream in{std::string(detail::builtinConfigText())};
        try {
            impl->config = OCIO::Config::CreateFromStream(in);
            impl->config->validate();
        } catch (const OCIO::Exception& e) {
            throw Error("dustdome's built-in OpenColorIO config (" +
                        std::string(detail::builtinConfigSourcePath()) +
                        ") does not load: " + e.what());
        }
        return impl;
    }();
    return ColorConfig(s_builtin);
}

ColorConfig ColorConfig::fromFile(const std::filesystem::path& file) {
    return ColorConfig(std::make_shared<const Impl>(loadFile(file, ConfigOrigin::File)));
}

ColorConfig ColorConfig::select(const std::optional<std::filesystem::path>& ocioOption) {
    if (ocioOption) return fromFile(*ocioOption);
    const char* env = std::getenv("OCIO");
    if (env && *env)
        return ColorConfig(std::make_shared<const Impl>(loadFile(env, ConfigOrigin::Environment)));
    return builtin();
}

ConfigOrigin ColorConfig::origin() const {
    return m_impl->origin;
}
const std::filesystem::path& ColorConfig::path() const {
    return m_impl->path;
}

std::string ColorConfig::describe() const {
    switch (m_impl->origin) {
        case ConfigOrigin::Builtin:
            return "built-in config";
        case ConfigOrigin::Environment:
            return "config '" + m_impl->path.string() + "' named by $OCIO";
        case ConfigOrigin::File:
            return "config '" + m_impl->path.string() + "' given by --ocio";
    }
    return "config";
}

std::string ColorConfig::name() const {
    const char* n = m_impl->config->getName();
    return n ? n : "";
}

std::vector<std::string> ColorConfig::colorSpaces() const {
    std::vector<std::string> names;
    const auto& c = m_impl->config;
    for (int i = 0; i < c->getNumColorSpaces(); ++i)
        names.emplace_back(c->getColorSpaceNameByIndex(i));
    return names;
}

std::vector<std::string> ColorConfig::displays() const {
    std::vector<std::string> names;
    const auto& c = m_impl->config;
    for (int i = 0; i < c->getNumDisplays(); ++i) names.emplace_back(c->getDisplay(i));
    return names;
}

std::vector<std::string> ColorConfig::views(const std::string& display) const {
    std::vector<std::string> names;
    const auto& c = m_impl->config;
    for (int i = 0; i < c->getNumViews(display.c_str()); ++i)
        names.emplace_back(c->getView(display.c_str(), i));
    return names;
}

std::string ColorConfig::defaultDisplay() const {
    return m_impl->config->getDefaultDisplay();
}
std::string ColorConfig::defaultView(const std::string& display) const {
    return m_impl->config->getDefaultView(display.c_str());
}

std::string ColorConfig::colorSpace(std::string_view nameAliasOrRole,
                                    std::string_view purpose) const {
    // getColorSpace resolves names, aliases and roles (OCIO 2.1 Config::getColorSpace).
    const std::string key(nameAliasOrRole);
    const auto cs = m_impl->config->getColorSpace(key.c_str());
    if (!cs)
        throw Error("the OCIO " + describe() + " has no color space '" + key + "' for " +
                    std::string(purpose) + didYouMean(key, colorSpaces()) + " (color spaces: " +
                    joined(colorSpaces()) + ")");
    return cs->getName();
}

bool ColorConfig::isSceneReferredColor(const std::string& canonicalName) const {
    const auto cs = m_impl->config->getColorSpace(canonicalName.c_str());
    return cs && !cs->isData() && cs->getReferenceSpaceType() == OCIO::REFERENCE_SPACE_SCENE;
}

}  // namespace dustdome::color
