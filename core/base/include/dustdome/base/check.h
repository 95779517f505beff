#pragma once
// Internal invariants (contract violations, not user mistakes): print where and abort.
// In the style of pbrt-v4's util/check.h; DD_DCHECK compiles away in release builds.
#include <string>

namespace dustdome::detail {
[[noreturn]] void checkFailed(const char* file, int line, const char* expr, const std::string& msg);
}

#define DD_CHECK(cond)                                                                  \
    do {                                                                                \
        if (!(cond)) ::dustdome::detail::checkFailed(__FILE__, __LINE__, #cond, {});    \
    } while (false)

#define DD_CHECK_MSG(cond, msg)                                                         \
    do {                                                                                \
        if (!(cond)) ::dustdome::detail::checkFailed(__FILE__, __LINE__, #cond, (msg)); \
    } while (false)

#ifdef NDEBUG
#define DD_DCHECK(cond) \
    do {                \
    } while (false)
#else
#define DD_DCHECK(cond) DD_CHECK(cond)
#endif
