#pragma once
// docs/show-format.md's parameter reference, generated from the declarations (schema.h), so that
// the documentation cannot drift from the validator. `dustdome docs show-format` prints or updates
// it; a test fails when the committed file is out of date.
#include <optional>
#include <string>
#include <string_view>

namespace dustdome::timeline {

inline constexpr std::string_view k_referenceBegin =
    "<!-- BEGIN GENERATED: dustdome docs show-format -->";
inline constexpr std::string_view k_referenceEnd = "<!-- END GENERATED -->";

// The Markdown reference of every section and parameter, with the interpolation modes.
std::string showFormatReference();

// `document` with the text between the markers replaced by the current reference, or nothing if
// the markers are missing.
std::optional<std::string> updateShowFormatDocument(std::string_view document);

}  // namespace dustdome::timeline
