#include "dustdome/sky/catalog.h"

#include "dustdome/base/atomic_file.h"
#include "dustdome/base/error.h"

#include <algorithm>
#include <bit>
#include <charconv>
#include <cmath>
#include <cstring>
#include <istream>
#include <limits>
#include <numbers>
#include <optional>

namespace dustdome::sky {

static_assert(std::endian::native == std::endian::little, "the catalog file is little-endian");
static_assert(sizeof(CatalogStar) == k_catalogRecordBytes);

namespace {

template <class T>
T load(std::span<const std::byte> bytes, std::size_t offset) {
    T v;
    std::memcpy(&v, bytes.data() + offset, sizeof v);
    return v;
}

template <class T>
void store(std::vector<std::byte>& out, std::size_t offset, T v) {
    std::memcpy(out.data() + offset, &v, sizeof v);
}

}  // namespace

StarCatalog StarCatalog::fromBytes(std::span<const std::byte> bytes, std::string_view origin) {
    const std::string where(origin);
    if (bytes.size() < k_catalogHeaderBytes)
        throw Error(where + ": not a dustdome star catalog (" + std::to_string(bytes.size()) +
                    " bytes, shorter than the " + std::to_string(k_catalogHeaderBytes) +
                    "-byte header)");
    if (std::memcmp(bytes.data(), k_catalogMagic, sizeof k_catalogMagic) != 0)
        throw Error(where +
                    ": not a dustdome star catalog (no DDSTARS header; make one with "
                    "`dustdome sky convert`)");
    const auto version = load<std::uint32_t>(bytes, 8);
    if (version != k_catalogVersion)
        throw Error(where + ": star catalog version " + std::to_string(version) +
                    ", this dustdome reads version " + std::to_string(k_catalogVersion));
    const auto recordBytes = load<std::uint32_t>(bytes, 12);
    if (recordBytes != k_catalogRecordBytes)
        throw Error(where + ": star catalog records of " + std::to_string(recordBytes) +
                    " bytes, version 1 has " + std::to_string(k_catalogRecordBytes));
    const auto count = load<std::uint64_t>(bytes, 16);
    const std::uint64_t available = (bytes.size() - k_catalogHeaderBytes) / k_catalogRecordBytes;
    if (count > k_maxCatalogStars)
        throw Error(where + ": the header says " + std::to_string(count) +
                    " stars, more than the " + std::to_string(k_maxCatalogStars) + " read");
    if (count != available || (bytes.size() - k_catalogHeaderBytes) % k_catalogRecordBytes != 0)
        throw Error(where + ": the header says " + std::to_string(count) + " stars (" +
                    std::to_string(k_catalogHeaderBytes + count * k_catalogRecordBytes) +
                    " bytes), the file has " + std::to_string(bytes.size()) + " bytes");
    StarCatalog c;
    c.magnitudeLimit = load<float>(bytes, 24);
    c.stars.resize(std::size_t(count));
    if (count > 0)
        std::memcpy(c.stars.data(), bytes.data() + k_catalogHeaderBytes,
                    std::size_t(count) * k_catalogRecordBytes);
    for (std::size_t i = 0; i < c.stars.size(); ++i) {
        const CatalogStar& s = c.stars[i];
        if (!std::isfinite(s.raRad) || !std::isfinite(s.decRad) || !std::isfinite(s.vMag) ||
            std::abs(s.decRad) > float(std::numbers::pi / 2 + 1e-6))
            throw Error(where + ": star " + std::to_string(i) +
                        " has a position or magnitude that is not finite "
                        "or a declination beyond a pole");
    }
    return c;
}

StarCatalog StarCatalog::read(const std::filesystem::path& file) {
    const std::uint64_t limit = k_catalogHeaderBytes + k_maxCatalogStars * k_catalogRecordBytes;
    const std::string bytes = readFile(file, limit);
    return fromBytes(std::as_bytes(std::span(bytes.data(), bytes.size())), file.generic_string());
}

std::vector<std::byte> StarCatalog::toBytes() const {
    std::vector<std::byte> out(k_catalogHeaderBytes + stars.size() * k_catalogRecordBytes);
    std::memcpy(out.data(), k_catalogMagic, sizeof k_catalogMagic);
    store<std::uint32_t>(out, 8, k_catalogVersion);
    store<std::uint32_t>(out, 12, std::uint32_t(k_catalogRecordBytes));
    store<std::uint64_t>(out, 16, std::uint64_t(stars.size()));
    store<float>(out, 24, magnitudeLimit);
    store<std::uint32_t>(out, 28, 0);
    if (!stars.empty())
        std::memcpy(out.data() + k_catalogHeaderBytes, stars.data(),
                    stars.size() * k_catalogRecordBytes);
    return out;
}

void StarCatalog::write(const std::filesystem::path& file) const {
    const std::vector<std::byte> b = toBytes();
    writeFileAtomically(file, std::string_view(reinterpret_cast<const char*>(b.data()), b.size()));
}

namespace {

// A fixed-width numeric field of a stars.dat line: columns [col, col + width), blanks allowed
// around the number; nullopt when the field is all blank.
std::optional<double> field(std::string_view line, std::size_t col, std::size_t width,
                            const SourceLocation& at, std::string_view what) {
    SourceLocation here = at;
    here.column = int(col) + 1;
    if (line.size() < col + width)
        throw InputError(here, std::string(what) + ": the line ends before this field");
    std::string_view f = line.substr(col, width);
    while (!f.empty() && f.front() == ' ') f.remove_prefix(1);
    while (!f.empty() && f.back() == ' ') f.remove_suffix(1);
    if (f.empty()) return std::nullopt;
    if (f.front() == '+') f.remove_prefix(1);
    double v = 0.0;
    const auto [end, ec] = std::from_chars(f.data(), f.data() + f.size(), v);
    if (ec != std::errc() || end != f.data() + f.size() || !std::isfinite(v))
        throw InputError(here, std::string(what) + " '" + printable(line.substr(col, width)) +
                                   "' is not a number");
    return v;
}

double required(std::string_view line, std::size_t col, std::size_t width, const SourceLocation& at,
                std::string_view what) {
    const std::optional<double> v = field(line, col, width, at, what);
    if (!v) {
        SourceLocation here = at;
        here.column = int(col) + 1;
        throw InputError(here, std::string(what) + " is blank");
    }
    return *v;
}

}  // namespace

StarCatalog parseKStarsCatalog(std::istream& in, std::string_view origin, double magnitudeLimit) {
    StarCatalog c;
    c.magnitudeLimit = float(magnitudeLimit);
    std::string line;
    int lineNo = 0;
    constexpr double k_degPerHour = 15.0;
    constexpr double k_rad = std::numbers::pi / 180.0;
    while (std::getline(in, line)) {
        ++lineNo;
        if (!line.empty() && line.back() == '\r') line.pop_back();
        if (line.empty() || line.front() == '#') continue;
        const SourceLocation at{std::string(origin), lineNo, 0};
        const double vMag = required(line, 46, 5, at, "V magnitude");
        if (vMag > magnitudeLimit) continue;  // brightest first, but do not rely on it
        const double h = required(line, 0, 2, at, "RA hours"),
                     m = required(line, 2, 2, at, "RA minutes"),
                     s = required(line, 4, 5, at, "RA seconds");
        SourceLocation decAt = at;
        decAt.column = 11;
        const char sign = line.size() > 10 ? line[10] : ' ';
        if (sign != '+' && sign != '-')
            throw InputError(
                decAt, "declination sign '" + printable(std::string(1, sign)) + "' is not + or -");
        const double dd = required(line, 11, 2, at, "Dec degrees"),
                     dm = required(line, 13, 2, at, "Dec minutes"),
                     ds = required(line, 15, 4, at, "Dec seconds");
        const double raDeg = k_degPerHour * (h + m / 60.0 + s / 3600.0);
        const double decDeg = (sign == '-' ? -1.0 : 1.0) * (dd + dm / 60.0 + ds / 3600.0);
        if (!(raDeg >= 0.0 && raDeg < 360.0) || !(std::abs(decDeg) <= 90.0)) {
            SourceLocation here = at;
            here.column = 1;
            throw InputError(here, "position out of range (RA " + std::to_string(raDeg) +
                                       " deg, Dec " + std::to_string(decDeg) + " deg)");
        }
        const std::optional<double> bv = field(line, 51, 5, at, "B-V");
        c.stars.push_back({float(raDeg * k_rad), float(decDeg * k_rad), float(vMag),
                           bv ? float(*bv) : std::numeric_limits<float>::quiet_NaN()});
    }
    if (in.bad()) throw Error(std::string(origin) + ": read error");
    std::stable_sort(c.stars.begin(), c.stars.end(),
                     [](const CatalogStar& a, const CatalogStar& b) { return a.vMag < b.vMag; });
    return c;
}

}  // namespace dustdome::sky
