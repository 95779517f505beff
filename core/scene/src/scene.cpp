#include "dustdome/scene/scene.h"

#include "dustdome/base/check.h"

#include <cstdio>
#include <vector>

namespace dustdome::scene {

std::string_view toString(VolumeSourceKind k) {
    switch (k) {
        case VolumeSourceKind::None:
            return "none";
        case VolumeSourceKind::Generator:
            return "generator";
        case VolumeSourceKind::File:
            return "file";
    }
    return "?";
}
std::string_view toString(CameraAim a) {
    return a == CameraAim::LookAt ? "look_at" : "orientation";
}
std::string_view toString(Metering m) {
    return m == Metering::Auto ? "auto" : "off";
}
std::string_view toString(StarColorMode m) {
    return m == StarColorMode::Rgb ? "rgb" : "temperature";
}
std::string_view toString(SkyCatalog c) {
    switch (c) {
        case SkyCatalog::None:
            return "none";
        case SkyCatalog::Builtin:
            return "builtin";
        case SkyCatalog::File:
            return "file";
    }
    return "?";
}

std::string_view toString(MultipleScattering m) {
    return m == MultipleScattering::Hierarchy ? "hierarchy" : "object";
}

std::string_view toString(QualityPreset q) {
    switch (q) {
        case QualityPreset::Draft:
            return "draft";
        case QualityPreset::Preview:
            return "preview";
        case QualityPreset::Final:
            return "final";
        case QualityPreset::Reference:
            return "reference";
    }
    return "?";
}

std::optional<QualityPreset> qualityPresetFromString(std::string_view name) {
    for (QualityPreset q : {QualityPreset::Draft, QualityPreset::Preview, QualityPreset::Final, QualityPreset::Reference})
        if (toString(q) == name) return q;
    return std::nullopt;
}
std::string_view toString(ImageFormat f) {
    switch (f) {
        case ImageFormat::Exr:
            return "exr";
        case ImageFormat::Png:
            return "png";
        case ImageFormat::Tiff:
            return "tiff";
        case ImageFormat::Jpeg:
            return "jpeg";
    }
    return "?";
}
std::string_view extensionOf(ImageFormat f) {
    switch (f) {
        case ImageFormat::Tiff:
            return "tif";
        case ImageFormat::Jpeg:
            return "jpg";
        default:
            return toString(f);
    }
}
std::string_view toString(ExrPixelType t) {
    return t == ExrPixelType::Float ? "float" : "half";
}

namespace {
// The '/'-separated components of a relative path ("a//b" has an empty one).
std::vector<std::string_view> components(std::string_view path) {
    std::vector<std::string_view> out;
    std::size_t start = 0;
    for (;;) {
        const std::size_t slash = path.find('/', start);
        out.push_back(path.substr(start, slash - start));
        if (slash == std::string_view::npos) return out;
        start = slash + 1;
    }
}

// Calls onText for literal runs and onField(name, width) for each {name} or {name:0Nd}.
// Returns an error description, or "" when the pattern is well formed.
template <class Text, class Field>
std::string scanPattern(std::string_view p, Text onText, Field onField) {
    std::size_t i = 0;
    while (i < p.size()) {
        const std::size_t open = p.find_first_of("{}", i);
        if (open == std::string_view::npos) {
            onText(p.substr(i));
            break;
        }
        onText(p.substr(i, open - i));
        if (p[open] == '}') return "unmatched '}' at character " + std::to_string(open + 1);
        const std::size_t close = p.find('}', open);
        if (close == std::string_view::npos)
            return "unmatched '{' at character " + std::to_string(open + 1);
        std::string_view field = p.substr(open + 1, close - open - 1);
        int width = 0;
        const std::size_t colon = field.find(':');
        std::string_view name = field.substr(0, colon);
        if (colon != std::string_view::npos) {
            // The only format spec is Python's zero-padded integer, "0Nd" (1 <= N <= 18).
            std::string_view spec = field.substr(colon + 1);
            const bool ok = spec.size() >= 3 && spec.size() <= 4 && spec.front() == '0' &&
                            spec.back() == 'd' && spec[1] >= '0' && spec[1] <= '9' &&
                            (spec.size() == 3 || (spec[2] >= '0' && spec[2] <= '9'));
            if (ok) width = std::stoi(std::string(spec.substr(1, spec.size() - 2)));
            if (!ok || width < 1 || width > 18 || name != "frame")
                return "bad format '{" + std::string(field) +
                       "}': only {frame:0Nd} with 1 <= N <= 18 takes a format";
        }
        if (name != "show" && name != "frame" && name != "ext")
            return "unknown placeholder '{" + std::string(name) +
                   "}' (known: {show}, {frame}, {frame:0Nd}, {ext})";
        onField(name, width);
        i = close + 1;
    }
    return {};
}
}  // namespace

std::string checkFramePattern(std::string_view pattern) {
    bool hasFrame = false;
    std::string err = scanPattern(
        pattern, [](std::string_view) {},
        [&](std::string_view name, int) { hasFrame |= name == "frame"; });
    if (!err.empty()) return err;
    if (!hasFrame) return "needs a {frame} placeholder so that frames get distinct names";
    if (!pattern.empty() && pattern.front() == '/')
        return "must be relative to the output folder, not an absolute path";
    if (pattern.find('\\') != std::string_view::npos)
        return "must not contain '\\' (use '/' for subfolders)";
    for (std::string_view c : components(pattern))
        if (c == "..") return "must not leave the output folder (a '..' component)";
    return {};
}

std::string checkShowName(std::string_view name) {
    if (name.empty()) return "must not be empty";
    if (name == "." || name == "..") return "must not be '.' or '..' (it names files)";
    if (name.find_first_of("/\\") != std::string_view::npos)
        return "must not contain '/' or '\\' (it names files)";
    for (const char c : name)
        if (static_cast<unsigned char>(c) < 0x20 || c == 0x7f)
            return "must not contain control characters (it names files)";
    return {};
}

std::string checkFramePath(const Output& output, std::string_view showName) {
    // Only {show} varies between shows; {frame} gives digits and a sign, {ext} a format's
    // extension, none of which can make or join a '..' component. One frame per format checks
    // them all.
    for (const ImageFormat f : k_imageFormats) {
        const std::string path = framePath(output, showName, 0, f);
        if (!path.empty() && path.front() == '/')
            return "gives the absolute path '" + path + "'; frames must stay in the output folder";
        for (std::string_view c : components(path))
            if (c.empty() || c == "." || c == "..")
                return "gives the path '" + path + "', whose component '" + std::string(c) +
                       "' is not a file or folder name; frames must stay in the output folder";
    }
    return {};
}

std::string framePath(const Output& output, std::string_view showName, std::int64_t frame,
                      ImageFormat format) {
    std::string out;
    const std::string err = scanPattern(
        output.pattern, [&](std::string_view t) { out += t; },
        [&](std::string_view name, int width) {
            if (name == "show") {
                out += showName;
            } else if (name == "ext") {
                out += extensionOf(format);
            } else {
                char buf[32];
                std::snprintf(buf, sizeof buf, "%0*lld", width, static_cast<long long>(frame));
                out += buf;
            }
        });
    DD_CHECK_MSG(err.empty(), err);
    return out;
}

}  // namespace dustdome::scene
