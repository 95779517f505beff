#include "dustdome/timeline/schema.h"

#include "dustdome/optics/extinction.h"

#include "dustdome/optics/spectral_types.h"

#include <cstdio>
#include <string>
#include <unordered_map>

namespace dustdome::timeline {

std::string_view toString(ParamType type) {
    switch (type) {
        case ParamType::Number:
            return "number";
        case ParamType::Integer:
            return "integer";
        case ParamType::Vec3:
            return "vec3";
        case ParamType::Color:
            return "color";
        case ParamType::Orientation:
            return "quaternion";
        case ParamType::Temperature:
            return "temperature";
        case ParamType::String:
            return "string";
        case ParamType::Path:
            return "path";
        case ParamType::Enum:
            return "enum";
        case ParamType::EnumList:
            return "enum list";
    }
    return "?";
}

bool Range::contains(double v) const {
    if (minOpen ? !(v > min) : !(v >= min)) return false;
    if (maxOpen ? !(v < max) : !(v <= max)) return false;
    return true;
}

namespace {
std::string num(double v) {
    char buf[32];
    std::snprintf(buf, sizeof buf, "%.10g", v);
    return buf;
}
}  // namespace

std::string Range::describe() const {
    if (nonZero) {
        Range r = *this;
        r.nonZero = false;
        const std::string rest = r.describe();
        return rest.empty() ? "not zero" : rest + ", not zero";
    }
    const bool lo = min > -std::numeric_limits<double>::infinity();
    const bool hi = max < std::numeric_limits<double>::infinity();
    if (lo && hi) {
        if (min == max) return "exactly " + num(min);
        return std::string("in ") + (minOpen ? "(" : "[") + num(min) + ", " + num(max) +
               (maxOpen ? ")" : "]");
    }
    if (lo) return (minOpen ? "> " : ">= ") + num(min);
    if (hi) return (maxOpen ? "< " : "<= ") + num(max);
    return {};
}

std::string ParamDecl::path() const {
    return section.empty() ? std::string(key) : std::string(section) + "." + std::string(key);
}

namespace {

constexpr double k_inf = std::numeric_limits<double>::infinity();
constexpr Range k_any{};
constexpr Range k_positive{0.0, k_inf, true, false};
constexpr Range k_nonNegative{0.0, k_inf, false, false};
constexpr Range k_nonZero{-k_inf, k_inf, false, false, true};
constexpr Range closed(double a, double b) {
    return Range{a, b, false, false};
}
// World coordinates and lengths (pc), and the components of directions and colours: within
// 1 Gpc, far beyond any nebula, so that differences, squared distances (< 1e19 pc^2) and the
// look-at frame stay finite in double and float32 alike (issue 18: a camera at 1.7e308
// overflowed lookAtOrientation and rendered black).
constexpr double k_far = 1e9;
constexpr Range k_world = closed(-k_far, k_far);
constexpr Range k_length{0.0, k_far, true, false};
constexpr Range k_direction{-k_far, k_far, false, false, true};
constexpr Range k_colour = closed(0.0, k_far);
constexpr double k_lastFrame = double(scene::k_maxFrame);
constexpr Range open(double a, double b) {
    return Range{a, b, true, true};
}

// Binding constructors: `expr` names the scene field, with `s` the scene and `i` the list index.
#define DD_NUM(expr)                                                               \
    Binding {                                                                      \
        .number = [](Scene& s, std::size_t i) -> double& { return (void)i, expr; } \
    }
#define DD_VEC(expr)                                                                 \
    Binding {                                                                        \
        .vec3 = [](Scene& s, std::size_t i) -> glm::dvec3& { return (void)i, expr; } \
    }
#define DD_QUAT(expr)                                                                \
    Binding {                                                                        \
        .quat = [](Scene& s, std::size_t i) -> glm::dquat& { return (void)i, expr; } \
    }
#define DD_INT(type, expr)                                       \
    Binding {                                                    \
        .integer = [](Scene& s, std::size_t i, std::int64_t v) { \
            (void)i;                                             \
            expr = static_cast<type>(v);                         \
        }                                                        \
    }
#define DD_TEXT(expr)                                                                    \
    Binding {                                                                            \
        .text = [](Scene& s, std::size_t i, const std::string& v) { (void)i, expr = v; } \
    }
// Handled by the parser itself (mutually exclusive keys, derived values).
#define DD_SPECIAL \
    Binding {}

std::vector<ParamDecl> makeParameters() {
    using P = ParamType;
    using scene::ExrPixelType;
    using scene::ImageFormat;
    using scene::QualityPreset;
    // clang-format off
    std::vector<ParamDecl> p = {
    {"", "version", P::Integer, false, closed(1, 1), "1", false, "",
     "show-file format version", {}, DD_SPECIAL},

    {"show", "name", P::String, false, k_any, "", true, "",
     "the show's name, used in output file names ({show})", {}, DD_TEXT(s.show.name)},
    {"show", "fps", P::Number, false, closed(0.001, 1000), "30", false, "1/s",
     "frames per second; a frame's time is frame / fps", {}, DD_NUM(s.show.fps)},
    {"show", "frame_start", P::Integer, false, closed(0, k_lastFrame), "0", false, "frame",
     "first frame (inclusive)", {}, DD_INT(std::int64_t, s.show.firstFrame)},
    {"show", "frame_end", P::Integer, false, closed(0, k_lastFrame), "", false, "frame",
     "last frame (inclusive); give this or duration", {}, DD_SPECIAL},
    {"show", "duration", P::Number, false, k_positive, "", false, "s",
     "length of the show; frame_end = frame_start + round(duration * fps) - 1", {}, DD_SPECIAL},

    {"dome", "size", P::Integer, false, closed(16, 16384), "1024", false, "px",
     "domemaster edge length (the frame is square)", {}, DD_INT(int, s.dome.size)},
    {"dome", "fov", P::Number, false, Range{0, 360, true, false}, "180", false, "deg",
     "fisheye field of view", {}, DD_NUM(s.dome.fovDeg)},
    {"dome", "tilt", P::Number, true, closed(-90, 90), "0", false, "deg",
     "elevation on the dome at which the camera's forward direction appears", {},
     DD_NUM(s.dome.tiltDeg)},

    {"camera", "position", P::Vec3, true, k_world, "[0, 0, 10]", false, "pc",
     "camera position in the world", {}, DD_VEC(s.camera.position)},
    {"camera", "look_at", P::Vec3, true, k_world, "", false, "pc",
     "point the camera looks at (instead of orientation); interpolates as a point", {},
     DD_VEC(s.camera.target)},
    {"camera", "up", P::Vec3, true, k_direction, "[0, 1, 0]", false, "",
     "world direction that appears up when aiming with look_at", {}, DD_VEC(s.camera.up)},
    {"camera", "orientation", P::Orientation, true, k_nonZero, "{w: 1, x: 0, y: 0, z: 0}", false,
     "", "rotation from camera-local (+X right, +Y up, looking along -Z) to world", {},
     DD_QUAT(s.camera.orientation)},
    {"camera", "fov", P::Number, true, open(0, 180), "60", false, "deg",
     "vertical field of view of perspective stills (the dome uses dome.fov)", {},
     DD_NUM(s.camera.perspectiveFovDeg)},
    {"camera", "exposure", P::Number, true, closed(-64, 64), "0", false, "stops",
     "radiance times 2^exposure before the view transform; with metering auto, stops added to "
     "the metered exposure", {},
     DD_NUM(s.camera.exposure)},
    {"camera", "metering", P::Enum, false, k_any, "auto", false, "",
     "auto: each frame's exposure metered from the nebula, smoothed over time (docs/color.md "
     "Exposure); off: camera.exposure alone",
     {"off", "auto"},
     Binding{.choice = [](Scene& s, std::size_t, int c) { s.camera.metering = scene::Metering(c); }}},

    {"nebula", "interstellar_extinction", P::Number, true, k_nonNegative, "0", false, "",
     "V-band optical depth of interstellar dust in front of everything seen (paper 000 sec. 5)", {},
     DD_NUM(s.nebula.interstellarExtinction)},

    {"nebula.dust", "density", P::Number, false, k_nonNegative, "1", false, "tau_sct/pc",
     "V-band scattering depth per pc where the relative density is 1", {},
     DD_NUM(s.nebula.dust.density)},
    {"nebula.dust", "density_scale", P::Number, true, k_nonNegative, "1", false, "",
     "animatable factor on the density", {}, DD_NUM(s.nebula.dust.densityScale)},
    {"nebula.dust", "file", P::Path, false, k_any, "", false, "",
     "dust from a file (.vdb or a raw grid's .json sidecar) instead of the generator", {},
     DD_SPECIAL},
    {"nebula.dust", "grid", P::String, false, k_any, "density", false, "",
     "grid name inside the file", {}, DD_TEXT(s.nebula.dust.grid)},

    {"nebula.dust.box", "origin", P::Vec3, false, k_world, "[-5, -5, -5]", false, "pc",
     "minimum corner of the dust box", {}, DD_VEC(s.nebula.dust.box.origin)},
    {"nebula.dust.box", "size", P::Vec3, false, k_length, "[10, 10, 10]", false, "pc",
     "extent of the dust box along x, y, z", {}, DD_VEC(s.nebula.dust.box.size)},

    {"nebula.dust.generator", "resolution", P::Integer, false, closed(8, 2048), "128", false,
     "voxels", "voxels along the box's longest edge", {},
     DD_INT(int, s.nebula.dust.generator.resolution)},
    // The recipe is applied before the section's other keys, whatever their order (show.cpp), and
    // they override it; so they have no defaults of their own: each recipe's are its own
    // (scene::namedRecipe, listed in docs/volumes.md).
    {"nebula.dust.generator", "recipe", P::Enum, false, k_any, "bubble", false, "",
     "named recipe that sets every other key's default (docs/volumes.md, Recipes)",
     {scene::recipeNames().begin(), scene::recipeNames().end()},
     Binding{.choice = [](Scene& s, std::size_t, int c) {
         const int resolution = s.nebula.dust.generator.resolution;
         s.nebula.dust.generator = scene::namedRecipe(scene::recipeNames()[std::size_t(c)]);
         s.nebula.dust.generator.resolution = resolution;
     }}},
    {"nebula.dust.generator", "seed", P::Integer, false, closed(0, 4294967295.0), "", false, "",
     "noise permutation seed", {}, DD_INT(std::uint32_t, s.nebula.dust.generator.seed)},
    {"nebula.dust.generator", "center", P::Vec3, false, closed(-1, 1), "", false, "box",
     "bubble centre in box coordinates (-1 to 1 per axis)", {},
     DD_VEC(s.nebula.dust.generator.center)},
    {"nebula.dust.generator", "bubble_radius", P::Number, false, k_positive, "", false,
     "half-extent", "inner radius of the swept-up shell", {},
     DD_NUM(s.nebula.dust.generator.bubbleRadius)},
    {"nebula.dust.generator", "bubble_density", P::Number, false, k_nonNegative, "", false,
     "relative", "density inside the bubble", {}, DD_NUM(s.nebula.dust.generator.bubbleDensity)},
    {"nebula.dust.generator", "shell_thickness", P::Number, false, k_positive, "", false,
     "half-extent", "width of the shell's sharp rise", {},
     DD_NUM(s.nebula.dust.generator.shellThickness)},
    {"nebula.dust.generator", "falloff_length", P::Number, false, k_positive, "", false,
     "half-extent", "e-folding length of the density beyond the shell", {},
     DD_NUM(s.nebula.dust.generator.falloffLength)},
    {"nebula.dust.generator", "cloud_direction", P::Vec3, false, k_direction, "", false,
     "", "direction from the centre toward the dense far-side cloud", {},
     DD_VEC(s.nebula.dust.generator.cloudDirection)},
    {"nebula.dust.generator", "cloud_distance", P::Number, false, k_nonNegative, "", false,
     "half-extent", "distance from the centre to the cloud's front", {},
     DD_NUM(s.nebula.dust.generator.cloudDistance)},
    {"nebula.dust.generator", "cloud_edge_width", P::Number, false, k_positive, "", false,
     "half-extent", "softness of the cloud's front", {},
     DD_NUM(s.nebula.dust.generator.cloudEdgeWidth)},
    {"nebula.dust.generator", "cloud_density", P::Number, false, k_nonNegative, "", false,
     "relative", "density of the far-side cloud", {},
     DD_NUM(s.nebula.dust.generator.cloudDensity)},
    {"nebula.dust.generator", "globule_center", P::Vec3, false, closed(-1, 1), "", false, "box",
     "centre of a dense globule in box coordinates", {},
     DD_VEC(s.nebula.dust.generator.globuleCenter)},
    {"nebula.dust.generator", "globule_radius", P::Number, false, k_positive, "", false,
     "half-extent", "radius of the globule (its density falls to 0 there)", {},
     DD_NUM(s.nebula.dust.generator.globuleRadius)},
    {"nebula.dust.generator", "globule_density", P::Number, false, k_nonNegative, "", false,
     "relative", "central density of the globule; 0: none", {},
     DD_NUM(s.nebula.dust.generator.globuleDensity)},
    {"nebula.dust.generator", "noise_amplitude", P::Number, false, closed(0, 3), "", false,
     "", "standard deviation of ln(density) from the turbulence (lognormal; 0: smooth)", {},
     DD_NUM(s.nebula.dust.generator.noiseAmplitude)},
    {"nebula.dust.generator", "noise_frequency", P::Number, false, k_positive, "", false,
     "cycles", "noise cycles across the box's longest edge", {},
     DD_NUM(s.nebula.dust.generator.noiseFrequency)},
    {"nebula.dust.generator", "noise_octaves", P::Integer, false, closed(1, 16), "", false, "",
     "fractal noise octaves", {}, DD_INT(int, s.nebula.dust.generator.noiseOctaves)},
    {"nebula.dust.generator", "noise_persistence", P::Number, false, closed(0, 1), "", false,
     "", "amplitude ratio between successive octaves", {},
     DD_NUM(s.nebula.dust.generator.noisePersistence)},
    {"nebula.dust.generator", "noise_ridge", P::Number, false, closed(0, 1), "", false, "",
     "0: fBm (clumps), 1: ridged noise (sheets and filaments), between: a mix", {},
     DD_NUM(s.nebula.dust.generator.noiseRidge)},
    {"nebula.dust.generator", "noise_warp", P::Number, false, k_nonNegative, "", false, "cycles",
     "domain warp that folds the noise into wisps: displacement per unit of warp noise", {},
     DD_NUM(s.nebula.dust.generator.noiseWarp)},
    {"nebula.dust.generator", "edge_falloff", P::Number, false, closed(0, 1), "", false,
     "half-extent", "width of the soft fade to 0 at the box's faces (0: a hard edge)", {},
     DD_NUM(s.nebula.dust.generator.edgeFalloff)},

    {"nebula.optics", "albedo", P::Number, true, closed(0, 1), "0.6", false, "",
     "single-scattering albedo a (tau_opt = tau_sct / a)", {}, DD_NUM(s.nebula.optics.albedo)},
    {"nebula.optics", "g", P::Number, true, open(-1, 1), "0.6", false, "",
     "Henyey-Greenstein asymmetry parameter", {}, DD_NUM(s.nebula.optics.g)},
    // The extinction laws' range (optics/extinction.h): render refuses anything else, so the
    // schema does (issue 20: R_V 7 validated and failed the render).
    {"nebula.optics", "rv", P::Number, true, closed(optics::k_minRv, optics::k_maxRv), "3.1", false, "",
     "R_V of the Cardelli-Clayton-Mathis (1989) extinction law", {},
     DD_NUM(s.nebula.optics.rv)},

    {"nebula.emission", "file", P::Path, false, k_any, "", false, "",
     "emission (ionized gas) from a file (.vdb or a raw grid's .json sidecar); none if absent",
     {}, DD_SPECIAL},
    {"nebula.emission", "grid", P::String, false, k_any, "emission", false, "",
     "grid name inside the file", {}, DD_TEXT(s.nebula.emission.grid)},
    {"nebula.emission", "strength", P::Number, true, k_nonNegative, "1", false, "1/pc",
     "factor on the grid's values: scene-linear radiance per pc", {},
     DD_NUM(s.nebula.emission.strength)},
    {"nebula.emission", "color", P::Color, true, k_colour, "[1, 1, 1]", false, "",
     "linear RGB tint of the emission", {}, DD_VEC(s.nebula.emission.color)},
    {"nebula.emission.box", "origin", P::Vec3, false, k_world, "", false, "pc",
     "minimum corner of the emission box (default: the dust box)", {},
     DD_VEC(s.nebula.emission.box.origin)},
    {"nebula.emission.box", "size", P::Vec3, false, k_length, "", false, "pc",
     "extent of the emission box (default: the dust box)", {},
     DD_VEC(s.nebula.emission.box.size)},

    {"stars", "name", P::String, false, k_any, "", true, "",
     "the star's name, unique in the show", {}, DD_TEXT(s.stars[i].name)},
    {"stars", "position", P::Vec3, true, k_world, "[0, 0, 0]", false, "pc",
     "star position in the world", {}, DD_VEC(s.stars[i].position)},
    {"stars", "luminosity", P::Number, true, k_positive, "1", false, "L_sun",
     "bolometric luminosity in solar luminosities", {}, DD_NUM(s.stars[i].luminosity)},
    {"stars", "temperature", P::Temperature, true, k_positive, "5772", false, "K",
     "effective temperature (or a spectral type such as K3III per key); sets the color", {},
     DD_NUM(s.stars[i].temperatureK)},
    {"stars", "spectral_type", P::String, false, k_any, "", false, "",
     "MK spectral type and luminosity class instead of temperature (O3-M9 V, O3-M5 IV to I; "
     "e.g. B1V, K3III, M2Iab; docs/optics.md)", {}, DD_SPECIAL},
    {"stars", "color", P::Color, true, k_colour, "", false, "",
     "explicit linear RGB instead of temperature; multiplies the luminosity", {},
     DD_VEC(s.stars[i].rgb)},

    {"background", "file", P::Path, false, k_any, "", false, "",
     "equirectangular image beyond the nebula (EXR: working-space radiance; PNG/TIFF: sRGB-encoded)",
     {}, DD_TEXT(s.background.file)},
    {"background", "exposure", P::Number, false, closed(-64, 64), "0", false, "stops",
     "brightness of the background on the display: its values times 2^exposure, whatever the "
     "camera's exposure (metered or not); the dust in front still dims it", {},
     DD_NUM(s.background.exposure)},
    {"background", "rotation", P::Number, false, closed(-360, 360), "0", false, "deg",
     "turn of the background about world +Y: +90 moves what was along -Z to +X", {},
     DD_NUM(s.background.rotationDeg)},

    {"sky", "catalog", P::Enum, false, k_any, "none", false, "",
     "the real sky's stars at infinity: none, the embedded catalog to V = 6.5 (builtin), or `file`",
     {"none", "builtin", "file"},
     Binding{.choice = [](Scene& s, std::size_t, int c) { s.sky.catalog = scene::SkyCatalog(c); }}},
    {"sky", "file", P::Path, false, k_any, "", false, "",
     "a catalog made by `dustdome sky convert` (with catalog: file)", {}, DD_TEXT(s.sky.file)},
    {"sky", "magnitude_limit", P::Number, true, closed(-2, 20), "6.5", false, "mag",
     "faintest V magnitude drawn", {}, DD_NUM(s.sky.magnitudeLimit)},
    {"sky", "exposure", P::Number, true, closed(-64, 64), "0", false, "stops",
     "brightness of the catalog stars on the display, whatever the camera's exposure (metered or "
     "not): 0 puts a V = 0 star's core at white on a 4K dome (docs/sky.md \"Exposure\")", {},
     DD_NUM(s.sky.exposureStops)},
    {"sky", "ra", P::Number, false, closed(0, 360), "0", false, "deg",
     "right ascension (J2000) of the sky direction along world -Z, e.g. a real nebula's", {},
     DD_NUM(s.sky.raDeg)},
    {"sky", "dec", P::Number, false, closed(-90, 90), "0", false, "deg",
     "declination (J2000) of the sky direction along world -Z; celestial north leans to +Y", {},
     DD_NUM(s.sky.decDeg)},

    {"quality", "preset", P::Enum, false, k_any, "preview", false, "",
     "render quality: draft, preview and final are the ray-caster's presets; reference is the "
     "Monte-Carlo path tracer, every order of scattering, rendered down to quality.noise (slow: "
     "docs/rendering-shows.md The reference quality)",
     {"draft", "preview", "final", "reference"},
     Binding{.choice = [](Scene& s, std::size_t, int c) { s.quality = QualityPreset(c); }}},
    {"quality", "noise", P::Number, false, closed(0.1, 50), "2", false, "%",
     "quality: reference: each view takes passes of more paths until its Monte-Carlo noise (the "
     "90th percentile of the standard error over the value, among the lit pixels) is at most this",
     {}, DD_NUM(s.referenceNoisePercent)},
    {"quality", "source", P::Enum, false, k_any, "lit", false, "",
     "the single-scattered source: lit (baked once per camera position, one fetch per sample) or "
     "exact (evaluated per sample, the reference; docs/rendering.md The lit volume)",
     {"lit", "exact"},
     Binding{.choice = [](Scene& s, std::size_t, int c) { s.exactSource = c == 1; }}},
    {"quality", "multiple_scattering", P::Enum, false, k_any, "hierarchy", false, "",
     "light scattered more than once: object (every order, photons from the stars through the "
     "dust, conserving energy) or hierarchy (paper 000 section 4.2's image-space levels; "
     "docs/rendering.md Multiple scattering)",
     {"object", "hierarchy"},
     Binding{.choice = [](Scene& s, std::size_t, int c) { s.multipleScattering = scene::MultipleScattering(c); }}},

    {"output", "directory", P::Path, false, k_any, "renders", false, "",
     "where frames go, relative to the show file's folder", {}, DD_TEXT(s.output.directory)},
    {"output", "pattern", P::String, false, k_any, "\"{show}.{frame:05d}.{ext}\"", false, "",
     "frame file name: {show}, {frame} or {frame:0Nd} (N digits), {ext}", {},
     DD_TEXT(s.output.pattern)},
    {"output", "formats", P::EnumList, false, k_any, "[exr]", false, "",
     "image formats written per frame: the EXR always, and display-referred previews "
     "(docs/rendering-shows.md)", {"exr", "png", "tiff", "jpeg"},
     Binding{.choiceList =
                 [](Scene& s, std::size_t, const std::vector<int>& c) {
                     s.output.formats.clear();
                     for (int f : c) s.output.formats.push_back(ImageFormat(f));
                 }}},
    {"output", "exr_pixel_type", P::Enum, false, k_any, "half", false, "",
     "EXR channel type", {"half", "float"},
     Binding{.choice = [](Scene& s, std::size_t, int c) { s.output.exrPixelType = ExrPixelType(c); }}},
    {"output", "exr_colorspace", P::String, false, k_any, "ACES2065-1", false, "",
     "OCIO scene-linear color space of EXR frames", {}, DD_TEXT(s.output.exrColorspace)},
    {"output", "png_bits", P::Enum, false, k_any, "8", false, "bits",
     "PNG bit depth per channel (8 bits are dithered)", {"8", "16"},
     Binding{.choice = [](Scene& s, std::size_t, int c) { s.output.pngBits = c == 0 ? 8 : 16; }}},
    {"output", "tiff_bits", P::Enum, false, k_any, "16", false, "bits",
     "TIFF bit depth per channel (8 bits are dithered)", {"8", "16"},
     Binding{.choice = [](Scene& s, std::size_t, int c) { s.output.tiffBits = c == 0 ? 8 : 16; }}},
    {"output", "jpeg_quality", P::Integer, false, closed(1, 100), "95", false, "",
     "JPEG quality (libjpeg's scale; 4:4:4, no chroma subsampling)", {},
     DD_INT(int, s.output.jpegQuality)},
    {"output", "ocio_display", P::String, false, k_any, "\"\"", false, "",
     "OCIO display for PNG previews; empty: the config's default", {},
     DD_TEXT(s.output.ocioDisplay)},
    {"output", "ocio_view", P::String, false, k_any, "\"\"", false, "",
     "OCIO view for PNG previews; empty: the display's default", {},
     DD_TEXT(s.output.ocioView)},

    // Review guides only (fisheye/guides.h): never a frame's pixels, so not in its state hash.
    {"guides", "theatre_tilt", P::Number, false, closed(0, 90), "0", false, "deg",
     "the forward tilt of the dome the show is made for (0: flat); the sweet spot rises with it, "
     "and the dome-interior view's dome is tilted by it", {}, DD_NUM(s.guides.theatreTiltDeg)},
    {"guides", "sweet_spot_elevation", P::Number, false, closed(0, 90), "45", false, "deg",
     "the sweet spot's centre: this far above the theatre's horizontal, on the front meridian", {},
     DD_NUM(s.guides.sweetSpotElevationDeg)},
    {"guides", "sweet_spot_radius", P::Number, false, closed(0, 90), "10", false, "deg",
     "the sweet spot: within this angle of its centre", {}, DD_NUM(s.guides.sweetSpotRadiusDeg)},
    {"guides", "safe_action_radius", P::Number, false, closed(0, 180), "45", false, "deg",
     "the safe-action zone: within this angle of the sweet spot's centre", {},
     DD_NUM(s.guides.safeActionRadiusDeg)},
    {"guides", "safe_action_floor", P::Number, false, closed(-90, 90), "5", false, "deg",
     "the safe-action zone: at least this high above the spring line", {},
     DD_NUM(s.guides.safeActionFloorDeg)},
    };
    // clang-format on
    return p;
}

const std::vector<ParamDecl>& parameterTable() {
    static const std::vector<ParamDecl> table = makeParameters();
    return table;
}

constexpr SectionDecl k_sections[] = {
    {"", false, "The top level of a show file."},
    {"show", false, "What the show is called and which frames it has."},
    {"dome", false, "The domemaster frames."},
    {"camera", false,
     "Where the camera is and where it looks: give `look_at` (with `up`) or `orientation`, not "
     "both. Without either the camera looks along world -Z."},
    {"nebula", false, "The dust and gas."},
    {"nebula.dust", false,
     "Dust: from the generator (default) or from `file`, not both. Density is V-band scattering "
     "depth per parsec."},
    {"nebula.dust.box", false, "Where the dust grid sits in the world."},
    {"nebula.dust.generator", false,
     "The synthetic reflection nebula of paper 000 section 4.3 (scene::DustGeneratorRecipe). "
     "`recipe` (bubble, filaments, globule, cavity) sets every other key's default; keys given "
     "override it, in any order. Each recipe's values and a still of it are in docs/volumes.md. "
     "density = edge fade x (shell, cloud and globule profile) x exp(noise_amplitude n - "
     "noise_amplitude^2/2), n of zero mean and unit RMS over the box. "
     "Changing these rebuilds the volume, so they are not animatable."},
    {"nebula.optics", false, "Dust optics, the same in all channels except through R_V."},
    {"nebula.emission", false, "Emission by ionized gas; none unless `file` is given."},
    {"nebula.emission.box", false, "Where the emission grid sits in the world."},
    {"stars", true,
     "A list of stars. Give at most one of `temperature`, `spectral_type` and `color`; "
     "without any the star has the Sun's temperature."},
    {"background", false,
     "An optional star field or sky beyond the nebula, seen through the dust (dimmed per channel "
     "by its transmittance, not scattered). Column u = 0.5 + atan2(x, -z)/360deg, row v from the "
     "zenith (+Y) at the top (docs/rendering.md, Background). Not animatable: changing it reloads "
     "the image."},
    {"sky", false,
     "The real sky: catalog stars at infinity (directions only), drawn with the stars' "
     "point-spread function and dimmed by the dust on their line of sight (docs/sky.md). "
     "Flux from V (the Sun's M_V = 4.83 as the zero point), colour from B-V."},
    {"quality", false, "Render quality."},
    {"output", false, "Where and how frames are written."},
    {"guides", false,
     "Where the audience looks, drawn by the review guides (`still --guides`, `render --guides`, "
     "the preview's G key; docs/rendering-shows.md \"Dome guides\"), from the tilt of the theatre's "
     "dome (`theatre_tilt`; `dome.tilt` is where the camera's forward direction appears, which "
     "shows for flat domes often tilt up). No standard gives these numbers: the defaults follow "
     "production practice (a flat dome's sweet spot 45 deg up, raised by a dome's tilt). Never in "
     "a delivered frame."},
};

}  // namespace

std::span<const ParamDecl> parameters() {
    return parameterTable();
}
std::span<const SectionDecl> sections() {
    return k_sections;
}

const ParamDecl* findParameter(std::string_view section, std::string_view key) {
    // By "section\nkey" in a hash table: the parser asks once per key of a show (a million times
    // for a 10 MB file of unknown keys, where the linear search was 8% of the time).
    static const std::unordered_map<std::string, const ParamDecl*> byPath = [] {
        std::unordered_map<std::string, const ParamDecl*> m;
        for (const ParamDecl& p : parameterTable())
            m.emplace(std::string(p.section) + '\n' + std::string(p.key), &p);
        return m;
    }();
    std::string k;
    k.reserve(section.size() + 1 + key.size());
    k.append(section).append(1, '\n').append(key);
    const auto it = byPath.find(k);
    return it == byPath.end() ? nullptr : it->second;
}

const SectionDecl* findSection(std::string_view path) {
    for (const SectionDecl& s : k_sections)
        if (s.path == path) return &s;
    return nullptr;
}

std::vector<std::string> sectionKeys(std::string_view section) {
    std::vector<std::string> keys;
    for (const ParamDecl& p : parameterTable())
        if (p.section == section) keys.emplace_back(p.key);
    for (const SectionDecl& s : k_sections) {
        if (s.path.empty()) continue;
        const std::size_t dot = s.path.rfind('.');
        const std::string_view parent =
            dot == std::string_view::npos ? std::string_view{} : s.path.substr(0, dot);
        if (parent == section)
            keys.emplace_back(dot == std::string_view::npos ? s.path : s.path.substr(dot + 1));
    }
    return keys;
}

}  // namespace dustdome::timeline
