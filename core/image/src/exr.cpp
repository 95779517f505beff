#include "dustdome/image/exr.h"

#include "dustdome/base/atomic_file.h"
#include "dustdome/base/check.h"
#include "dustdome/base/error.h"

#include <ImfChannelList.h>
#include <ImfChromaticitiesAttribute.h>
#include <ImfFloatAttribute.h>
#include <ImfFrameBuffer.h>
#include <ImfHeader.h>
#include <ImfInputFile.h>
#include <ImfIntAttribute.h>
#include <ImfOutputFile.h>
#include <ImfStandardAttributes.h>
#include <ImfStringAttribute.h>
#include <ImfThreading.h>
#include <OpenEXRConfig.h>
#include <half.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <thread>

namespace dustdome::image {
namespace fs = std::filesystem;

Image::Image(int w, int h, std::vector<std::string> names)
    : width(w), height(h), channels(std::move(names)),
      pixels(std::size_t(w) * std::size_t(h) * channels.size(), 0.0f) {
    DD_CHECK(w >= 0 && h >= 0);
}

std::optional<std::size_t> Image::channelIndex(const std::string& name) const {
    const auto it = std::find(channels.begin(), channels.end(), name);
    if (it == channels.end()) return std::nullopt;
    return std::size_t(it - channels.begin());
}

namespace {
struct CompressionName {
    ExrCompression value;
    const char* name;
    Imf::Compression imf;
};
constexpr CompressionName k_compressions[] = {
    {ExrCompression::None, "none", Imf::NO_COMPRESSION},
    {ExrCompression::Zip, "zip", Imf::ZIP_COMPRESSION},
    {ExrCompression::Zips, "zips", Imf::ZIPS_COMPRESSION},
    {ExrCompression::Piz, "piz", Imf::PIZ_COMPRESSION},
    {ExrCompression::Dwaa, "dwaa", Imf::DWAA_COMPRESSION},
    {ExrCompression::Dwab, "dwab", Imf::DWAB_COMPRESSION},
};

Imf::Compression toImf(ExrCompression c) {
    for (const auto& e : k_compressions)
        if (e.value == c) return e.imf;
    DD_CHECK_MSG(false, "unknown ExrCompression");
}
}  // namespace

ExrCompression parseExrCompression(const std::string& name) {
    std::string names;
    for (const auto& e : k_compressions) {
        if (name == e.name) return e.value;
        names += names.empty() ? "" : ", ";
        names += e.name;
    }
    throw Error("unknown EXR compression '" + name + "' (expected one of " + names + ")");
}

const char* exrCompressionName(ExrCompression c) {
    for (const auto& e : k_compressions)
        if (e.value == c) return e.name;
    return "?";
}

std::size_t writeExr(const fs::path& path, const Image& img, const ExrWriteOptions& options) {
    DD_CHECK(img.pixels.size() == std::size_t(img.width) * std::size_t(img.height) * img.channelCount());
    if (img.width <= 0 || img.height <= 0 || img.channels.empty())
        throw Error("cannot write '" + path.string() + "': the image is empty (" +
                    std::to_string(img.width) + "x" + std::to_string(img.height) + ", " +
                    std::to_string(img.channelCount()) + " channels)");

    // OpenEXR converts pixel types when reading but not when writing: half output needs a half
    // copy of the pixels, within the half range.
    const Imf::PixelType type = options.pixelType == ExrPixelType::Half ? Imf::HALF : Imf::FLOAT;
    std::vector<half> halves;
    std::size_t clamped = 0;
    const char* data = reinterpret_cast<const char*>(img.pixels.data());
    std::size_t sampleSize = sizeof(float);
    if (type == Imf::HALF) {
        halves.resize(img.pixels.size());
        for (std::size_t i = 0; i < img.pixels.size(); ++i) {
            float v = img.pixels[i];
            if (std::isnan(v)) {
                v = 0.0f;
                ++clamped;
            } else if (std::abs(v) > k_halfMax) {
                v = std::copysign(k_halfMax, v);
                ++clamped;
            }
            halves[i] = half(v);
        }
        data = reinterpret_cast<const char*>(halves.data());
        sampleSize = sizeof(half);
    }

    Imf::Header header(img.width, img.height);
    header.compression() = toImf(options.compression);
    for (const std::string& c : img.channels) header.channels().insert(c, Imf::Channel(type));
    for (const auto& [k, v] : options.attributes.strings)
        header.insert(k, Imf::StringAttribute(v));
    for (const auto& [k, v] : options.attributes.floats) header.insert(k, Imf::FloatAttribute(v));
    for (const auto& [k, v] : options.attributes.ints) header.insert(k, Imf::IntAttribute(v));
    if (const auto& c = options.attributes.chromaticities) {
        Imf::addChromaticities(header, Imf::Chromaticities({c->red[0], c->red[1]},
                                                           {c->green[0], c->green[1]},
                                                           {c->blue[0], c->blue[1]},
                                                           {c->white[0], c->white[1]}));
    }

    if (type == Imf::HALF && !options.clampedCountAttribute.empty())
        header.insert(options.clampedCountAttribute,
                      Imf::IntAttribute(int(std::min<std::size_t>(clamped, INT32_MAX))));
    const std::size_t stride = img.channelCount() * sampleSize;
    Imf::FrameBuffer fb;
    for (std::size_t c = 0; c < img.channelCount(); ++c) {
        char* base = const_cast<char*>(data + c * sampleSize);
        fb.insert(img.channels[c], Imf::Slice(type, base, stride, stride * std::size_t(img.width)));
    }

    AtomicFile file(path);
    try {
        Imf::OutputFile out(file.tempPath().c_str(), header, Imf::globalThreadCount());
        out.setFrameBuffer(fb);
        out.writePixels(img.height);
    } catch (const std::exception& e) {
        throw Error("cannot write EXR '" + path.string() + "': " + e.what());
    }
    file.commit();
    return clamped;
}

Image readExr(const fs::path& path, ExrAttributes* attributesOut) {
    if (!fs::exists(path)) throw Error("cannot read EXR '" + path.string() + "': no such file");
    try {
        Imf::InputFile in(path.c_str(), Imf::globalThreadCount());
        const Imf::Header& header = in.header();
        const Imath::Box2i dw = header.dataWindow();
        const int width = dw.max.x - dw.min.x + 1;
        const int height = dw.max.y - dw.min.y + 1;
        std::vector<std::string> names;
        for (auto it = header.channels().begin(); it != header.channels().end(); ++it)
            names.emplace_back(it.name());
        Image img(width, height, names);

        const std::size_t stride = img.channelCount() * sizeof(float);
        const std::size_t rowStride = stride * std::size_t(width);
        Imf::FrameBuffer fb;
        for (std::size_t c = 0; c < names.size(); ++c) {
            // Slices are addressed from the data window's origin (OpenEXR's convention).
            char* base = reinterpret_cast<char*>(img.pixels.data() + c) -
                         std::ptrdiff_t(dw.min.x) * std::ptrdiff_t(stride) -
                         std::ptrdiff_t(dw.min.y) * std::ptrdiff_t(rowStride);
            fb.insert(names[c], Imf::Slice(Imf::FLOAT, base, stride, rowStride));
        }
        in.setFrameBuffer(fb);
        in.readPixels(dw.min.y, dw.max.y);

        if (attributesOut) {
            *attributesOut = {};
            for (auto it = header.begin(); it != header.end(); ++it) {
                const Imf::Attribute& a = it.attribute();
                if (const auto* s = dynamic_cast<const Imf::StringAttribute*>(&a))
                    attributesOut->strings[it.name()] = s->value();
                else if (const auto* f = dynamic_cast<const Imf::FloatAttribute*>(&a))
                    attributesOut->floats[it.name()] = f->value();
                else if (const auto* i = dynamic_cast<const Imf::IntAttribute*>(&a))
                    attributesOut->ints[it.name()] = i->value();
            }
            if (Imf::hasChromaticities(header)) {
                const Imf::Chromaticities& c = Imf::chromaticities(header);
                attributesOut->chromaticities = Chromaticities{
                    {c.red.x, c.red.y}, {c.green.x, c.green.y}, {c.blue.x, c.blue.y},
                    {c.white.x, c.white.y}};
            }
        }
        return img;
    } catch (const Error&) {
        throw;
    } catch (const std::exception& e) {
        throw Error("cannot read EXR '" + path.string() + "': " + e.what());
    }
}

void setExrThreadCount(int threads) {
    if (threads <= 0) threads = int(std::max(1u, std::thread::hardware_concurrency()));
    Imf::setGlobalThreadCount(threads);
}

int exrThreadCount() { return Imf::globalThreadCount(); }

std::string openExrVersion() { return OPENEXR_VERSION_STRING; }

}  // namespace dustdome::image
