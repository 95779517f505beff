#pragma once
// Numbers as text: exact (round-trips a double, for cache keys) and short (for messages).
#include <string>

namespace dustdome {

std::string exactNumber(double v);  // "%.17g"
std::string shortNumber(double v);  // "%g"

}  // namespace dustdome
