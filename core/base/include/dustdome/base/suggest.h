#pragma once
// "Did you mean ...?" for unknown keys and names (STYLE.md: unknown keys are errors with a
// suggestion, as pbrt-v4 and Mitsuba report them).
#include <span>
#include <string>
#include <string_view>

namespace dustdome {

// Levenshtein distance between two ASCII strings.
std::size_t editDistance(std::string_view a, std::string_view b);

// The candidate closest to word if it is plausibly a misspelling (distance at most a third of
// the word's length, and at least 1 allowed), otherwise an empty string.
std::string closestMatch(std::string_view word, std::span<const std::string> candidates);

// " (did you mean 'x'?)" or "" — for appending to an error message.
std::string didYouMean(std::string_view word, std::span<const std::string> candidates);

}  // namespace dustdome
