#pragma once
// Fuzz targets for the parsers and the volume readers (issue 18). Each takes one input and must
// either accept it or refuse it with a dustdome::Error; anything else is a bug the driver reports:
// a crash or a sanitizer report, another exception, or an input that takes longer than the
// driver's time limit. The signature is libFuzzer's (LLVMFuzzerTestOneInput), so the same targets
// can run under libFuzzer where clang is available; CI runs them with the seeded mutation driver
// of fuzz_main.cpp, which needs only the project's own compiler.
#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

namespace dustdome::fuzz {

struct Target {
    const char* name;
    const char* what;
    // 0 when the input was accepted, 1 when it was refused with a dustdome::Error.
    int (*run)(const std::uint8_t* data, std::size_t size);
    // Seeds made by dustdome itself (valid files of the format), beside any given on the
    // command line.
    std::vector<std::string> (*builtinSeeds)();
    // Words worth inserting (YAML syntax, JSON keys, boundary numbers).
    const std::vector<std::string>* dictionary;
};

const std::vector<Target>& targets();

// The folder where targets write their inputs as files (readers take paths); made on first use,
// removed by the driver at exit.
const std::filesystem::path& scratchFolder();

}  // namespace dustdome::fuzz
