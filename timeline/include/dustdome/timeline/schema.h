#pragma once
// The show-file schema: every parameter declared once, with its type, range, default and one
// line of documentation (STYLE.md). The parser, the validator and the parameter reference in
// docs/show-format.md are all generated from this table (schema.cpp).
#include "dustdome/scene/scene.h"

#include <cstdint>
#include <limits>
#include <span>
#include <string>
#include <string_view>
#include <vector>

namespace dustdome::timeline {

enum class ParamType {
    Number,       // a real number
    Integer,      // a whole number
    Vec3,         // [x, y, z]
    Color,        // linear RGB [r, g, b]
    Orientation,  // quaternion {w, x, y, z} (or the list [w, x, y, z])
    Temperature,  // kelvin, or a spectral type name such as B5V
    String,       // text
    Path,         // a file path, relative to the show file's folder
    Enum,         // one of `choices`
    EnumList,     // one or a list of `choices`
};
std::string_view toString(ParamType type);

// A range of allowed values; for vectors it applies to every component.
struct Range {
    double min = -std::numeric_limits<double>::infinity();
    double max = std::numeric_limits<double>::infinity();
    bool minOpen = false;  // min itself excluded
    bool maxOpen = false;
    bool nonZero = false;  // vectors and orientations: the zero vector is excluded

    bool contains(double v) const;
    std::string describe() const;  // "in [0, 1]", "> 0", ... ; "" when unbounded
};

using Scene = scene::SceneState;

// Where a parameter's value goes in the scene. Exactly one member is set, matching the type;
// `index` is the element of a list section (stars[index]) and 0 elsewhere.
struct Binding {
    double& (*number)(Scene&, std::size_t) = nullptr;                 // Number, Temperature
    glm::dvec3& (*vec3)(Scene&, std::size_t) = nullptr;               // Vec3, Color
    glm::dquat& (*quat)(Scene&, std::size_t) = nullptr;               // Orientation
    void (*integer)(Scene&, std::size_t, std::int64_t) = nullptr;     // Integer
    void (*text)(Scene&, std::size_t, const std::string&) = nullptr;  // String, Path
    void (*choice)(Scene&, std::size_t, int) = nullptr;               // Enum: index in choices
    void (*choiceList)(Scene&, std::size_t, const std::vector<int>&) = nullptr;  // EnumList
};

struct ParamDecl {
    std::string_view section;  // dotted section path, "" for the top level
    std::string_view key;
    ParamType type;
    bool animatable;
    Range range;
    std::string_view defaultValue;  // YAML text; "" when there is none (see `required`)
    bool required;
    std::string_view unit;             // "pc", "K", "deg", ... or ""
    std::string_view doc;              // one line
    std::vector<std::string> choices;  // Enum, EnumList
    Binding bind;

    std::string path() const;  // "nebula.optics.albedo"
};

struct SectionDecl {
    std::string_view path;  // "nebula.dust.box"
    bool list;              // a list of maps (stars)
    std::string_view doc;
};

std::span<const ParamDecl> parameters();
std::span<const SectionDecl> sections();
const ParamDecl* findParameter(std::string_view section, std::string_view key);
const SectionDecl* findSection(std::string_view path);

// Keys allowed in a section: its parameters and its child sections, in declaration order.
std::vector<std::string> sectionKeys(std::string_view section);

// Keys of an animated value's map form, and of one key.
inline constexpr std::string_view k_curveKeys[] = {"keys", "interp", "constant_speed", "progress"};
inline constexpr std::string_view k_keyKeys[] = {"t", "frame", "value", "interp"};

}  // namespace dustdome::timeline
