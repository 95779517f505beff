#pragma once
// OpenGL error codes in messages: "OpenGL error 0x0505", the form the GL specification and the
// drivers' documentation use (GL_OUT_OF_MEMORY is 0x0505).
#include <epoxy/gl.h>

#include <cstdio>
#include <string>

namespace dustdome::gl {

inline std::string errorMessage(GLenum e) {
    char code[32];
    std::snprintf(code, sizeof code, "OpenGL error 0x%04x", unsigned(e));
    return code;
}

}  // namespace dustdome::gl
