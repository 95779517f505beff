#include "dustdome/base/error.h"

#include "dustdome/base/check.h"

#include <cstdio>
#include <cstdlib>

namespace dustdome {

std::string SourceLocation::str() const {
    std::string s = file.empty() ? std::string("<input>") : file;
    if (line > 0) {
        s += ':' + std::to_string(line);
        if (column > 0) s += ':' + std::to_string(column);
    }
    return s;
}

InputError::InputError(SourceLocation where, const std::string& what)
    : Error(where.str() + ": error: " + what), m_where(std::move(where)) {}

namespace detail {
void checkFailed(const char* file, int line, const char* expr, const std::string& msg) {
    std::fprintf(stderr, "%s:%d: internal error: check failed: %s%s%s\n", file, line, expr,
                 msg.empty() ? "" : ": ", msg.c_str());
    std::fflush(stderr);
    std::abort();
}
}  // namespace detail

}  // namespace dustdome
