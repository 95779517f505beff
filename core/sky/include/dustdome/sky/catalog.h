#pragma once
// A star catalog of the real sky (issue 23; docs/sky.md): J2000 positions, V magnitudes and B−V
// colours, in a compact binary file (layout below) made by `dustdome sky convert` from Debian's
// kstars-data catalog (Hipparcos and Tycho; ESA 1997, SP-1200), and a small one to V = 6.5
// embedded in the binary so that a show needs nothing installed.
//
// File layout, version 1, little-endian (never reorder; only add fields in a new version):
//   offset  0  char[8]  magic "DDSTARS\0"
//   offset  8  uint32   version (1)
//   offset 12  uint32   bytes per record (16)
//   offset 16  uint64   number of stars N
//   offset 24  float32  magnitude limit of the file (V)
//   offset 28  uint32   reserved (0)
//   offset 32  N records, brightest first:
//              float32 right ascension (rad, J2000), float32 declination (rad, J2000),
//              float32 V magnitude, float32 B−V (NaN where the source has none)
#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <iosfwd>
#include <span>
#include <string>
#include <string_view>
#include <vector>

namespace dustdome::sky {

struct CatalogStar {
    float raRad = 0.0f;    // right ascension, J2000
    float decRad = 0.0f;   // declination, J2000
    float vMag = 0.0f;     // Johnson V
    float bMinusV = 0.0f;  // Johnson B−V; NaN when unknown
};

inline constexpr char k_catalogMagic[8] = {'D', 'D', 'S', 'T', 'A', 'R', 'S', '\0'};
inline constexpr std::uint32_t k_catalogVersion = 1;
inline constexpr std::size_t k_catalogHeaderBytes = 32;
inline constexpr std::size_t k_catalogRecordBytes = 16;
// The largest file read: twice Tycho-2's 2.5 million stars.
inline constexpr std::uint64_t k_maxCatalogStars = 5'000'000;

struct StarCatalog {
    std::vector<CatalogStar> stars;  // brightest first
    float magnitudeLimit = 0.0f;

    // The file's bytes; `origin` names it in errors. Every size is checked against the bytes
    // there before anything is allocated. Throws dustdome::Error ("FILE: ...").
    static StarCatalog fromBytes(std::span<const std::byte> bytes, std::string_view origin);
    // One read of the whole file (its size checked first).
    static StarCatalog read(const std::filesystem::path& file);
    // The catalog to V = 6.5 embedded at build time (docs/sky.md).
    static const StarCatalog& builtin();

    std::vector<std::byte> toBytes() const;
    // Written through AtomicFile.
    void write(const std::filesystem::path& file) const;
};

// kstars-data's /usr/share/kstars/stars.dat (KStars' "Star catalog derived from the Hipparcos
// and Tycho star catalogs", text, one star per line, brightest first; '#' lines are comments):
// columns (0-based) 0-8 RA hhmmss.ss, 10-18 Dec sddmmss.s, 46-50 V, 51-55 B−V, as KStars'
// StarComponent reads them. Stars fainter than magnitudeLimit are left out. Throws
// dustdome::InputError at the line and column of a malformed field.
StarCatalog parseKStarsCatalog(std::istream& in, std::string_view origin, double magnitudeLimit);

// Where Debian's kstars-data puts it (scripts/debian-packages.txt).
inline constexpr std::string_view k_kstarsCatalogPath = "/usr/share/kstars/stars.dat";

}  // namespace dustdome::sky
