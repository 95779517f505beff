#include "dustdome/preview/camera_import.h"

#include "dustdome/base/error.h"

#include <glm/gtc/quaternion.hpp>

#include <algorithm>
#include <cctype>
#include <charconv>
#include <cmath>
#include <fstream>
#include <map>
#include <optional>
#include <sstream>

namespace dustdome::preview {

glm::dquat eulerToQuaternion(const glm::dvec3& degrees, const std::string& order) {
    std::string o = order;
    for (char& c : o) c = char(std::tolower(static_cast<unsigned char>(c)));
    const bool valid = o.size() == 3 && std::is_permutation(o.begin(), o.end(), std::string("xyz").begin());
    if (!valid)
        throw Error("rotation order '" + order + "' is not one of xyz, xzy, yxz, yzx, zxy, zyx");
    // The first axis's rotation acts first: q = q_third · q_second · q_first.
    glm::dquat q(1, 0, 0, 0);
    for (char axis : o) {
        const int i = axis - 'x';
        glm::dvec3 a(0.0);
        a[i] = 1.0;
        q = glm::angleAxis(glm::radians(degrees[i]), a) * q;
    }
    return glm::normalize(q);
}

namespace {

std::optional<double> number(std::string_view s) {
    while (!s.empty() && std::isspace(static_cast<unsigned char>(s.front()))) s.remove_prefix(1);
    while (!s.empty() && std::isspace(static_cast<unsigned char>(s.back()))) s.remove_suffix(1);
    double v = 0;
    const auto [p, ec] = std::from_chars(s.data(), s.data() + s.size(), v);
    if (ec != std::errc() || p != s.data() + s.size() || !std::isfinite(v)) return std::nullopt;
    return v;
}

std::vector<std::string> split(const std::string& line, bool csv) {
    std::vector<std::string> out;
    if (csv) {
        std::stringstream ss(line);
        std::string item;
        while (std::getline(ss, item, ',')) out.push_back(item);
    } else {
        std::istringstream ss(line);
        std::string item;
        while (ss >> item) out.push_back(item);
    }
    return out;
}

std::string trimmed(std::string s) {
    s.erase(0, s.find_first_not_of(" \t\r"));
    s.erase(s.find_last_not_of(" \t\r") + 1);
    for (char& c : s) c = char(std::tolower(static_cast<unsigned char>(c)));
    return s;
}

}  // namespace

std::vector<CameraPathSample> readCameraPath(const std::filesystem::path& file, double fps,
                                             const std::string& rotationOrder) {
    (void)eulerToQuaternion({0, 0, 0}, rotationOrder);  // the order's error before the file's
    std::ifstream in(file);
    if (!in) throw Error("cannot read the camera path '" + file.string() + "'");
    std::string ext = file.extension().string();
    for (char& c : ext) c = char(std::tolower(static_cast<unsigned char>(c)));
    if (ext != ".chan" && ext != ".csv")
        throw Error("camera path '" + file.string() + "': unknown type '" + ext + "' (.chan or .csv)");
    const bool csv = ext == ".csv";
    // Column of each field: .chan's fixed layout, or the CSV header's names.
    std::map<std::string, std::size_t> column;
    if (!csv) column = {{"frame", 0}, {"x", 1}, {"y", 2}, {"z", 3}, {"rx", 4}, {"ry", 5}, {"rz", 6}};
    std::vector<CameraPathSample> path;
    std::string line;
    int lineNo = 0;
    auto fail = [&](const std::string& what) {
        throw InputError(SourceLocation{file.string(), lineNo, 1}, what);
    };
    while (std::getline(in, line)) {
        ++lineNo;
        const std::string t = trimmed(line);
        if (t.empty() || t[0] == '#') continue;
        const std::vector<std::string> cells = split(line, csv);
        if (csv && column.empty()) {
            for (std::size_t i = 0; i < cells.size(); ++i) column[trimmed(cells[i])] = i;
            for (const char* need : {"x", "y", "z", "rx", "ry", "rz"})
                if (!column.count(need)) fail(std::string("the CSV header has no column '") + need + "'");
            if (!column.count("frame") && !column.count("t")) fail("the CSV header has neither 'frame' nor 't'");
            continue;
        }
        auto field = [&](const std::string& name) {
            const std::size_t i = column.at(name);
            if (i >= cells.size()) fail("no value for '" + name + "' (column " + std::to_string(i + 1) + ")");
            const auto v = number(cells[i]);
            if (!v) fail("'" + name + "' is not a finite number: '" + trimmed(cells[i]) + "'");
            return *v;
        };
        CameraPathSample s;
        if (column.count("frame")) {
            const double f = field("frame");
            if (f != std::floor(f) || std::abs(f) > 2147483647.0) fail("frame " + trimmed(cells[column["frame"]]) + " is not a whole frame number");
            s.frame = std::int64_t(f);
        } else {
            s.frame = std::llround(field("t") * fps);
        }
        s.position = {field("x"), field("y"), field("z")};
        s.orientation = eulerToQuaternion({field("rx"), field("ry"), field("rz")}, rotationOrder);
        if (!path.empty() && s.frame <= path.back().frame)
            fail("frame " + std::to_string(s.frame) + " is not after the previous line's " + std::to_string(path.back().frame));
        path.push_back(s);
    }
    if (path.empty()) throw Error("camera path '" + file.string() + "' has no keys");
    return path;
}

}  // namespace dustdome::preview
