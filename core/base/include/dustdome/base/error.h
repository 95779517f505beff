#pragma once
// User-facing errors. A mistake in a show file, a command line or an input file is an expected
// failure: it raises dustdome::Error (or a subclass) whose message says where and what, and the
// tool prints it and exits non-zero. Broken internal invariants use DD_CHECK (check.h) instead.
#include <stdexcept>
#include <string>

namespace dustdome {

class Error : public std::runtime_error {
public:
    using std::runtime_error::runtime_error;
};

// A place in an input file, printed as pbrt-v4's FileLoc does: "file:line:col".
struct SourceLocation {
    std::string file;
    int line = 0;    // 1-based; 0 when unknown
    int column = 0;  // 1-based; 0 when unknown

    std::string str() const;
};

// "file:line:col: error: message"
class InputError : public Error {
public:
    InputError(SourceLocation where, const std::string& what);
    const SourceLocation& where() const { return m_where; }

private:
    SourceLocation m_where;
};

}  // namespace dustdome
