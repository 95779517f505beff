#pragma once
#include <string_view>

namespace dustdome {
// The version of this build, "MAJOR.MINOR.PATCH" plus the git commit when known.
std::string_view versionString();
// Bumped whenever a computed cache entry (a scattering table, an illumination grid) would come out
// differently, so that caches written by older code are not reused.
inline constexpr int k_cacheCodeVersion = 1;
}  // namespace dustdome
