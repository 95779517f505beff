#pragma once
// CPU colour processors for frames: the working space to a scene-linear EXR delivery space, and
// the working space to a display/view for 8/16-bit previews. Both are built once per render and
// are safe to apply from several threads.
//
// Non-finite values (docs/color.md): before any transform, NaN becomes 0 and ±Inf becomes
// ±65504 (the largest half float, the most a half EXR frame can hold); after it, the same rule
// catches anything a studio config's transforms make non-finite. Finite values pass unchanged.
#include "dustdome/color/config.h"
#include "dustdome/image/exr.h"

#include <memory>
#include <optional>
#include <string>

namespace dustdome::color {

// The EXR 'chromaticities' attribute of a scene-linear space, for the spaces whose primaries
// are published: ACES2065-1 (SMPTE ST 2065-1), ACEScg (Academy S-2014-004) and
// Linear Rec.709 (sRGB) (ITU-R BT.709-6). Nothing for other names.
std::optional<image::Chromaticities> knownChromaticities(std::string_view canonicalSpace);

// The value that a non-finite channel value is replaced with (see above).
float finiteOrClamped(float v);

struct SceneLinearOptions {
    std::string workingSpace{k_workingSpace};
    std::string space{k_defaultExrSpace};  // name, alias or role in the config
    double exposureStops = 0.0;            // a gain of 2^stops in the working space
};

// Working space → a scene-linear delivery space.
class SceneLinearTransform {
public:
    // Throws dustdome::Error for an unknown space, or one that is display-referred or data.
    SceneLinearTransform(const ColorConfig& config, const SceneLinearOptions& options = {});
    ~SceneLinearTransform();
    SceneLinearTransform(SceneLinearTransform&&) noexcept;
    SceneLinearTransform& operator=(SceneLinearTransform&&) noexcept;

    // Converts the R, G and B channels in place (any other channel, alpha included, is left as
    // it is: the transforms are linear, so premultiplied alpha stays valid). Throws
    // dustdome::Error if the image lacks an R, G or B channel.
    void apply(image::Image& img) const;
    // count interleaved RGB triples in place.
    void applyRGB(float* rgb, std::size_t count) const;

    const std::string& space() const;  // canonical name
    // knownChromaticities(space()): what writeExr should record.
    std::optional<image::Chromaticities> chromaticities() const;

    struct Impl;

private:
    std::unique_ptr<Impl> m_impl;
};

struct DisplayOptions {
    std::string workingSpace{k_workingSpace};
    std::string display;         // empty: the config's default display
    std::string view;            // empty: the display's default view
    double exposureStops = 0.0;  // a gain of 2^stops in the working space, before the view
    // The input's colour is premultiplied by its A channel (as resampled domemasters are):
    // it is divided by alpha before the (non-linear) view and alpha is kept, straight, as PNG
    // and TIFF previews store it.
    bool premultipliedAlpha = true;
};

// Working space → display-encoded values (nominally [0, 1]; the PNG/TIFF writers clamp).
class DisplayTransform {
public:
    // Throws dustdome::Error naming an unknown display or view and listing the known ones.
    DisplayTransform(const ColorConfig& config, const DisplayOptions& options = {});
    ~DisplayTransform();
    DisplayTransform(DisplayTransform&&) noexcept;
    DisplayTransform& operator=(DisplayTransform&&) noexcept;

    void apply(image::Image& img) const;
    void applyRGB(float* rgb, std::size_t count) const;

    const std::string& display() const;
    const std::string& view() const;

    struct Impl;

private:
    std::unique_ptr<Impl> m_impl;
};

}  // namespace dustdome::color
