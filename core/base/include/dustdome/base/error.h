#pragma once
// User-facing errors. A mistake in a show file, a command line or an input file is an expected
// failure: it raises dustdome::Error (or a subclass) whose message says where and what, and the
// tool prints it and exits non-zero. Broken internal invariants use DD_CHECK (check.h) instead.
#include <stdexcept>
#include <string>
#include <string_view>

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

// "file:line:col: error: message", always one line: control characters in the file name or the
// message (a newline from a YAML block scalar, a tab) are printed escaped (printable()), so that
// every line of a tool's error output starts with its own location.
class InputError : public Error {
public:
    InputError(SourceLocation where, const std::string& what);
    const SourceLocation& where() const { return m_where; }

private:
    SourceLocation m_where;
};

// `text` with control characters escaped as C does (\n, \r, \t, \xNN for the rest and DEL), so
// that quoting a value never breaks a message across lines.
std::string printable(std::string_view text);

}  // namespace dustdome
