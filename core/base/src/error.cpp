#include "dustdome/base/error.h"

#include "dustdome/base/check.h"

#include <cstdio>
#include <cstdlib>

namespace dustdome {

std::string printable(std::string_view text) {
    std::string out;
    out.reserve(text.size());
    for (const char c : text) {
        const auto u = static_cast<unsigned char>(c);
        if (c == '\n') {
            out += "\\n";
        } else if (c == '\r') {
            out += "\\r";
        } else if (c == '\t') {
            out += "\\t";
        } else if (u < 0x20 || u == 0x7f) {
            char buf[8];
            std::snprintf(buf, sizeof buf, "\\x%02x", u);
            out += buf;
        } else {
            out += c;
        }
    }
    return out;
}

std::string SourceLocation::str() const {
    std::string s = file.empty() ? std::string("<input>") : printable(file);
    if (line > 0) {
        s += ':' + std::to_string(line);
        if (column > 0) s += ':' + std::to_string(column);
    }
    return s;
}

InputError::InputError(SourceLocation where, const std::string& what)
    : Error(where.str() + ": error: " + printable(what)), m_where(std::move(where)) {}

namespace detail {
void checkFailed(const char* file, int line, const char* expr, const std::string& msg) {
    std::fprintf(stderr, "%s:%d: internal error: check failed: %s%s%s\n", file, line, expr,
                 msg.empty() ? "" : ": ", msg.c_str());
    std::fflush(stderr);
    std::abort();
}
}  // namespace detail

}  // namespace dustdome
