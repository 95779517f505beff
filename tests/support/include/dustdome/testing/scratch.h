#pragma once
// A fresh folder per test under the build tree, removed when the test ends:
// <build>/test-scratch/<area>/<name>-<pid>. DUSTDOME_BINARY_DIR comes from dustdome_add_test.
#include <unistd.h>

#include <filesystem>
#include <string>
#include <system_error>

namespace dustdome::testing {

struct Scratch {
    std::filesystem::path dir;
    Scratch(const std::string& area, const std::string& name)
        : dir(std::filesystem::path(DUSTDOME_BINARY_DIR) / "test-scratch" / area /
              (name + "-" + std::to_string(::getpid()))) {
        std::filesystem::remove_all(dir);
        std::filesystem::create_directories(dir);
    }
    ~Scratch() {
        std::error_code ec;
        std::filesystem::remove_all(dir, ec);
    }
    Scratch(const Scratch&) = delete;
    Scratch& operator=(const Scratch&) = delete;
};

}  // namespace dustdome::testing
