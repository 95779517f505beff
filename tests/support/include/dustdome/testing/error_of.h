#pragma once
// For tests that assert the exact message of a user error (STYLE.md: OCIO_CHECK_THROW_WHAT).
#include "dustdome/base/error.h"

#include <string>
#include <utility>

namespace dustdome::testing {

// The message of the dustdome::Error that fn throws, or "(no error)".
template <class F>
std::string errorOf(F&& fn) {
    try {
        std::forward<F>(fn)();
    } catch (const Error& e) {
        return e.what();
    }
    return "(no error)";
}

}  // namespace dustdome::testing
