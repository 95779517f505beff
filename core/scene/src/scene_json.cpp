#include "dustdome/scene/scene_json.h"

#include <cmath>
#include <cstdio>

namespace dustdome::scene {
namespace {

// A minimal JSON writer: objects and arrays with two-space indentation.
class JsonWriter {
public:
    std::string take() { return std::move(m_out); }

    void beginObject(std::string_view key = {}) { open(key, '{'); }
    void endObject() { close('}'); }
    void beginArray(std::string_view key = {}) { open(key, '['); }
    void endArray() { close(']'); }

    void value(std::string_view key, double v) { item(key, number(v)); }
    void value(std::string_view key, std::int64_t v) { item(key, std::to_string(v)); }
    void value(std::string_view key, int v) { item(key, std::to_string(v)); }
    void value(std::string_view key, std::uint32_t v) { item(key, std::to_string(v)); }
    void value(std::string_view key, bool v) { item(key, v ? "true" : "false"); }
    void value(std::string_view key, std::string_view s) { item(key, quoted(s)); }
    void value(std::string_view key, const char* s) { item(key, quoted(s)); }
    void value(std::string_view key, const glm::dvec3& v) {
        std::string t = "[";
        t += number(v.x);
        t += ", ";
        t += number(v.y);
        t += ", ";
        t += number(v.z);
        t += ']';
        item(key, t);
    }
    void value(std::string_view key, const glm::dquat& q) {
        std::string t = "{\"w\": ";
        t += number(q.w);
        t += ", \"x\": ";
        t += number(q.x);
        t += ", \"y\": ";
        t += number(q.y);
        t += ", \"z\": ";
        t += number(q.z);
        t += '}';
        item(key, t);
    }

private:
    static std::string number(double v) {
        if (!std::isfinite(v)) return "null";  // JSON has no Inf/NaN; the scene never holds them
        char buf[32];
        std::snprintf(buf, sizeof buf, "%.17g", v);
        return buf;
    }
    static std::string quoted(std::string_view s) {
        std::string o = "\"";
        for (char c : s) {
            if (c == '"' || c == '\\') {
                o += '\\';
                o += c;
            } else if (static_cast<unsigned char>(c) < 0x20) {
                char buf[8];
                std::snprintf(buf, sizeof buf, "\\u%04x", c);
                o += buf;
            } else {
                o += c;
            }
        }
        o += '"';
        return o;
    }
    void prefix(std::string_view key) {
        if (!m_first.empty()) {
            if (!m_first.back()) m_out += ',';
            m_first.back() = false;
            m_out += '\n';
            m_out.append(2 * m_first.size(), ' ');
        }
        if (!key.empty()) {
            m_out += quoted(key);
            m_out += ": ";
        }
    }
    void item(std::string_view key, const std::string& text) {
        prefix(key);
        m_out += text;
    }
    void open(std::string_view key, char c) {
        prefix(key);
        m_out += c;
        m_first.push_back(true);
    }
    void close(char c) {
        const bool empty = m_first.back();
        m_first.pop_back();
        if (!empty) {
            m_out += '\n';
            m_out.append(2 * m_first.size(), ' ');
        }
        m_out += c;
    }

    std::string m_out;
    std::vector<bool> m_first;  // per open container: no item written yet
};

void writeBox(JsonWriter& w, const VolumeBox& b) {
    w.beginObject("box");
    w.value("origin", b.origin);
    w.value("size", b.size);
    w.endObject();
}

}  // namespace

std::string toJson(const SceneState& s) {
    JsonWriter w;
    w.beginObject();
    w.beginObject("show");
    w.value("name", s.show.name);
    w.value("source_file", s.show.sourceFile);
    char hash[20];
    std::snprintf(hash, sizeof hash, "%016llx", static_cast<unsigned long long>(s.show.sourceHash));
    w.value("source_hash", hash);
    w.value("fps", s.show.fps);
    w.value("frame_start", s.show.firstFrame);
    w.value("frame_end", s.show.lastFrame);
    w.endObject();

    w.beginObject("time");
    w.value("frame", s.time.frame);
    w.value("seconds", s.time.seconds);
    w.endObject();

    w.beginObject("dome");
    w.value("size", s.dome.size);
    w.value("fov", s.dome.fovDeg);
    w.value("tilt", s.dome.tiltDeg);
    w.endObject();

    w.beginObject("camera");
    w.value("position", s.camera.position);
    w.value("orientation", s.camera.orientation);
    w.value("aim", toString(s.camera.aim));
    if (s.camera.aim == CameraAim::LookAt) {
        w.value("look_at", s.camera.target);
        w.value("up", s.camera.up);
    }
    w.value("fov", s.camera.perspectiveFovDeg);
    w.value("exposure", s.camera.exposure);
    w.value("metering", toString(s.camera.metering));
    if (s.camera.metering == Metering::Auto) {
        w.value("metered_exposure", s.camera.meteredExposure);
        char window[17];
        std::snprintf(window, sizeof window, "%016llx", static_cast<unsigned long long>(s.camera.meteringWindow));
        w.value("metering_window", std::string(window));
    }
    w.endObject();

    w.beginObject("nebula");
    w.beginObject("dust");
    const DustSource& d = s.nebula.dust;
    w.value("kind", toString(d.kind));
    if (d.kind == VolumeSourceKind::Generator) {
        const DustGeneratorRecipe& g = d.generator;
        w.beginObject("generator");
        w.value("resolution", g.resolution);
        w.value("seed", g.seed);
        w.value("center", g.center);
        w.value("bubble_radius", g.bubbleRadius);
        w.value("bubble_density", g.bubbleDensity);
        w.value("shell_thickness", g.shellThickness);
        w.value("falloff_length", g.falloffLength);
        w.value("cloud_direction", g.cloudDirection);
        w.value("cloud_distance", g.cloudDistance);
        w.value("cloud_edge_width", g.cloudEdgeWidth);
        w.value("cloud_density", g.cloudDensity);
        w.value("globule_center", g.globuleCenter);
        w.value("globule_radius", g.globuleRadius);
        w.value("globule_density", g.globuleDensity);
        w.value("noise_amplitude", g.noiseAmplitude);
        w.value("noise_frequency", g.noiseFrequency);
        w.value("noise_octaves", g.noiseOctaves);
        w.value("noise_persistence", g.noisePersistence);
        w.value("noise_ridge", g.noiseRidge);
        w.value("noise_warp", g.noiseWarp);
        w.value("edge_falloff", g.edgeFalloff);
        w.endObject();
    } else {
        w.value("file", d.file);
        w.value("grid", d.grid);
    }
    writeBox(w, d.box);
    w.value("density", d.density);
    w.value("density_scale", d.densityScale);
    w.endObject();
    w.beginObject("optics");
    w.value("albedo", s.nebula.optics.albedo);
    w.value("g", s.nebula.optics.g);
    w.value("rv", s.nebula.optics.rv);
    w.endObject();
    w.beginObject("emission");
    const EmissionSource& e = s.nebula.emission;
    w.value("kind", toString(e.kind));
    if (e.kind == VolumeSourceKind::File) {
        w.value("file", e.file);
        w.value("grid", e.grid);
        writeBox(w, e.box);
        w.value("strength", e.strength);
        w.value("color", e.color);
    }
    w.endObject();
    w.value("interstellar_extinction", s.nebula.interstellarExtinction);
    w.endObject();

    w.beginArray("stars");
    for (const Star& star : s.stars) {
        w.beginObject();
        w.value("name", star.name);
        w.value("position", star.position);
        w.value("luminosity", star.luminosity);
        w.value("color_mode", toString(star.colorMode));
        if (star.colorMode == StarColorMode::Temperature) {
            w.value("temperature", star.temperatureK);
            if (!star.spectralType.empty()) w.value("spectral_type", star.spectralType);
        } else {
            w.value("color", star.rgb);
        }
        w.endObject();
    }
    w.endArray();

    w.beginObject("background");
    w.value("file", s.background.file);
    w.value("exposure", s.background.exposure);
    w.value("rotation", s.background.rotationDeg);
    w.endObject();

    w.beginObject("sky");
    w.value("catalog", toString(s.sky.catalog));
    w.value("file", s.sky.file);
    w.value("magnitude_limit", s.sky.magnitudeLimit);
    w.value("exposure", s.sky.exposureStops);
    w.value("ra", s.sky.raDeg);
    w.value("dec", s.sky.decDeg);
    w.endObject();

    w.beginObject("quality");
    w.value("preset", toString(s.quality));
    w.value("source", s.exactSource ? "exact" : "lit");
    w.value("multiple_scattering", toString(s.multipleScattering));
    w.endObject();

    w.beginObject("output");
    w.value("directory", s.output.directory);
    w.value("pattern", s.output.pattern);
    w.beginArray("formats");
    for (ImageFormat f : s.output.formats) w.value({}, toString(f));
    w.endArray();
    w.value("exr_pixel_type", toString(s.output.exrPixelType));
    w.value("exr_colorspace", s.output.exrColorspace);
    w.value("png_bits", s.output.pngBits);
    w.value("tiff_bits", s.output.tiffBits);
    w.value("jpeg_quality", s.output.jpegQuality);
    w.value("ocio_display", s.output.ocioDisplay);
    w.value("ocio_view", s.output.ocioView);
    w.endObject();
    w.endObject();
    std::string out = w.take();
    out += '\n';
    return out;
}

}  // namespace dustdome::scene
