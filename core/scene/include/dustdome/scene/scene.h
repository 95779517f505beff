#pragma once
// The evaluated scene state at one frame: everything the renderer needs, as plain structs.
// timeline/ fills it from a show file (docs/show-format.md); `dustdome eval` prints it as JSON
// (scene_json.h); the ray-caster and the dome output consume it. core knows nothing of show files.
//
// Units and frames, stated once (docs/show-format.md): lengths in parsecs (pc); the world frame is
// right-handed with +Y up; the camera-local frame is +X right, +Y up, looking along -Z (as glTF),
// and Camera::orientation maps camera-local vectors to world vectors. Angles are in degrees,
// temperatures in kelvin, luminosities in solar luminosities (L_sun), colors scene-linear RGB in
// the renderer's B/V/R working space (DESIGN.md).
#include "dustdome/scene/generator_recipe.h"

#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include <glm/gtc/quaternion.hpp>
#include <glm/vec3.hpp>

namespace dustdome::scene {

struct ShowInfo {
    std::string name;              // used in output file names ({show})
    std::string sourceFile;        // the show file as given
    std::uint64_t sourceHash = 0;  // StableHash of the show file's bytes (stamped into frames)
    double fps = 30.0;             // frames per second; t = frame / fps
    std::int64_t firstFrame = 0;   // inclusive
    std::int64_t lastFrame = 0;    // inclusive
};

struct FrameTime {
    std::int64_t frame = 0;
    double seconds = 0.0;  // frame / fps, never accumulated
};

struct Dome {
    int size = 1024;      // domemaster edge in pixels (square frame)
    double fovDeg = 180;  // fisheye field of view
    double tiltDeg = 0;   // elevation on the dome at which the camera's forward direction appears
};

// How the camera's orientation was given; the renderer only reads Camera::orientation.
enum class CameraAim { Orientation = 0, LookAt = 1 };

// How a frame's exposure is chosen (docs/color.md "Exposure"). Off: Camera::exposure is the
// exposure. Auto: the frame pipeline meters the nebula around the frame's time
// (sequence/exposure.h) and Camera::exposure is an offset from the metered value.
enum class Metering { Off = 0, Auto = 1 };

struct Camera {
    glm::dvec3 position{0.0, 0.0, 10.0};  // pc, world
    glm::dquat orientation{1, 0, 0, 0};   // unit; camera-local to world (glm order w, x, y, z)
    CameraAim aim = CameraAim::Orientation;
    glm::dvec3 target{0.0, 0.0, -1.0};  // look-at point (pc), meaningful when aim == LookAt
    glm::dvec3 up{0.0, 1.0, 0.0};       // world up hint for look-at
    double perspectiveFovDeg = 60.0;    // vertical FOV of perspective stills only
    double exposure = 0.0;              // stops: the exposure, or with Metering::Auto an offset
    Metering metering = Metering::Auto;
    // Filled by the frame pipeline's meter (sequence::ExposureMeter) when metering is Auto: the
    // metered stops, and a hash of the scene states the meter read (the frames of its time
    // window), which decides whether a rendered frame is still valid (sequence/frames.h).
    double meteredExposure = 0.0;
    std::uint64_t meteringWindow = 0;
};

// The stops a frame is exposed with: exposure, plus the metered value when metering is Auto.
inline double appliedExposure(const Camera& c) {
    return c.metering == Metering::Auto ? c.exposure + c.meteredExposure : c.exposure;
}

// An axis-aligned box in world coordinates.
struct VolumeBox {
    glm::dvec3 origin{-5.0};  // min corner, pc
    glm::dvec3 size{10.0};    // extent per axis, pc
};

enum class VolumeSourceKind { None = 0, Generator = 1, File = 2 };

struct DustSource {
    VolumeSourceKind kind = VolumeSourceKind::Generator;  // Generator or File
    DustGeneratorRecipe generator;                        // kind == Generator
    std::string file;              // kind == File: path resolved against the show's folder
    std::string grid = "density";  // grid name inside the file
    VolumeBox box;
    double density = 1.0;       // V-band scattering depth per pc (tau_sct/pc) at relative density 1
    double densityScale = 1.0;  // animatable multiplier of density
};

struct EmissionSource {
    VolumeSourceKind kind = VolumeSourceKind::None;  // None or File
    std::string file;
    std::string grid = "emission";
    VolumeBox box;
    double strength = 1.0;  // multiplies the grid: scene-linear radiance per pc
    glm::dvec3 color{1.0};  // linear RGB tint of the emission
};

struct DustOptics {
    double albedo = 0.6;  // single-scattering albedo a, [0, 1]
    double g = 0.6;       // Henyey-Greenstein asymmetry, (-1, 1)
    double rv = 3.1;      // R_V of the CCM89 extinction law, > 0
};

struct Nebula {
    DustSource dust;
    DustOptics optics;
    EmissionSource emission;
    double interstellarExtinction = 0.0;  // V-band optical depth in front of everything seen
};

enum class StarColorMode { Temperature = 0, Rgb = 1 };

struct Star {
    std::string name;
    glm::dvec3 position{0.0};  // pc, world
    double luminosity = 1.0;   // L_sun
    StarColorMode colorMode = StarColorMode::Temperature;
    double temperatureK = 5772.0;  // colorMode == Temperature (the Sun by default)
    std::string spectralType;      // when the temperature came from a constant spectral type
    glm::dvec3 rgb{1.0};           // colorMode == Rgb: linear RGB, multiplies the luminosity
};

// What lies beyond the nebula (issue 6 item 1): an equirectangular image (render_scene.h's
// RenderScene::background for the mapping), seen through the dust.
struct Background {
    std::string file;          // EXR, PNG or TIFF, resolved against the show's folder; empty: none
    double exposure = 0.0;     // stops: the image's values times 2^exposure
    double rotationDeg = 0.0;  // turn about world +Y: +90 moves what was along -Z to +X
};

// The real sky's stars behind the nebula (issue 23; docs/sky.md): a catalog at infinity,
// oriented so that the sky direction (ra, dec) lies along world -Z with celestial north toward +Y.
enum class SkyCatalog { None = 0, Builtin = 1, File = 2 };
struct Sky {
    SkyCatalog catalog = SkyCatalog::None;
    std::string file;             // SkyCatalog::File: a `dustdome sky convert` file (resolved)
    double magnitudeLimit = 6.5;  // V: fainter stars are left out
    // Stops over the sky's own reference brightness (render::skyFluxGain; docs/sky.md
    // "Exposure"), whatever the camera's exposure.
    double exposureStops = 0.0;
    double raDeg = 0.0;           // the sky direction along world -Z: right ascension (J2000)
    double decDeg = 0.0;          // and declination
};

// Stored enum: only add (STYLE.md). Draft, Preview and Final are the ray-caster's presets
// (render/auto_quality.h); Reference is the Monte-Carlo path tracer (accuracy/path_tracer.h)
// rendered to a noise target (SceneState::referenceNoisePercent; docs/rendering-shows.md "The
// reference quality").
enum class QualityPreset { Draft = 0, Preview = 1, Final = 2, Reference = 3 };
// How light scattered more than once is rendered (quality.multiple_scattering; docs/rendering.md
// "Multiple scattering"). Stored enum: only add (STYLE.md). Object: every order in object space
// (render/multiple_scattering.h); Hierarchy: paper 000 section 4.2's image-space multires levels.
enum class MultipleScattering { Object = 0, Hierarchy = 1 };

// Stored enum: only add (STYLE.md). Exr is the scene-linear delivery; the others hold the
// display-referred preview (docs/rendering-shows.md "Delivery formats").
enum class ImageFormat { Exr = 0, Png = 1, Tiff = 2, Jpeg = 3 };
inline constexpr ImageFormat k_imageFormats[] = {ImageFormat::Exr, ImageFormat::Png,
                                                 ImageFormat::Tiff, ImageFormat::Jpeg};
enum class ExrPixelType { Half = 0, Float = 1 };

struct Output {
    std::string directory = "renders";  // resolved against the show's folder
    // Placeholders: {show}, {frame} or {frame:0Nd} (zero-padded to N digits), {ext}.
    std::string pattern = "{show}.{frame:05d}.{ext}";
    std::vector<ImageFormat> formats{ImageFormat::Exr};
    ExrPixelType exrPixelType = ExrPixelType::Half;
    std::string exrColorspace = "ACES2065-1";  // scene-linear space of EXR frames
    int pngBits = 8;                           // 8 or 16
    int tiffBits = 16;                         // 8 or 16
    int jpegQuality = 95;                      // libjpeg's scale, 1-100
    std::string ocioDisplay;                   // empty: the config's default display
    std::string ocioView;                      // empty: the display's default view
};

// Where the audience looks, for the review guides only (fisheye::AudienceZones, the show's
// `guides` section): never part of a frame's pixels, so not in scene::toJson nor a frame's
// state hash.
struct Guides {
    double theatreTiltDeg = 0;          // the theatre's dome tilt (0: flat); also the dome-sim's
    double sweetSpotElevationDeg = 45;  // above the theatre's horizontal, on the front meridian
    double sweetSpotRadiusDeg = 10;
    double safeActionRadiusDeg = 45;  // about the sweet spot's centre
    double safeActionFloorDeg = 5;    // above the spring line
};

struct SceneState {
    ShowInfo show;
    FrameTime time;
    Dome dome;
    Camera camera;
    Nebula nebula;
    std::vector<Star> stars;
    Background background;
    Sky sky;
    QualityPreset quality = QualityPreset::Preview;
    // The exact per-sample source term instead of the lit volume (quality.source: exact; the
    // reference of the lit volume's error, docs/rendering.md "The lit volume").
    bool exactSource = false;
    // quality: reference: the relative noise, in per cent, each view is rendered down to
    // (quality.noise).
    double referenceNoisePercent = 2.0;
    MultipleScattering multipleScattering = MultipleScattering::Hierarchy;
    Output output;
    Guides guides;
};

// Stable names, as written in show files and JSON.
std::string_view toString(VolumeSourceKind k);
std::string_view toString(CameraAim a);
std::string_view toString(Metering m);
std::string_view toString(StarColorMode m);
std::string_view toString(QualityPreset q);
// The preset named as toString writes it; nothing for any other name.
std::optional<QualityPreset> qualityPresetFromString(std::string_view name);
std::string_view toString(MultipleScattering m);
std::string_view toString(SkyCatalog c);
std::string_view toString(ImageFormat f);       // exr, png, tiff, jpeg (show files, JSON)
std::string_view extensionOf(ImageFormat f);    // exr, png, tif, jpg ({ext} of output.pattern)
std::string_view toString(ExrPixelType t);

// The largest frame number: frames are stamped into EXR files as an int attribute
// (sequence/frames.h), so that a frame's stamp always names it.
inline constexpr std::int64_t k_maxFrame = 2147483647;

// The file name of a frame: output.pattern with its placeholders replaced (no directory).
// The pattern must have been checked by checkFramePattern.
std::string framePath(const Output& output, std::string_view showName, std::int64_t frame,
                      ImageFormat format);

// Checks a pattern; returns an empty string if it is valid, otherwise what is wrong with it:
// malformed placeholders, no {frame}, or a path that could leave the output folder (an absolute
// pattern, a '..' component, a backslash).
std::string checkFramePattern(std::string_view pattern);

// Checks a show's name, which is one file-name component in frame paths ({show}): not empty,
// not '.' or '..', no '/', '\', control characters or NUL. Empty when valid, else what is wrong.
std::string checkShowName(std::string_view name);

// Checks the frame paths of a checked pattern with the show's name filled in: every one must be
// a relative path with no empty, '.' or '..' component, so that it stays inside the output
// folder whatever the placeholders hold. Empty when valid, else what is wrong.
std::string checkFramePath(const Output& output, std::string_view showName);

}  // namespace dustdome::scene
