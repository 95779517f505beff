#pragma once
// A grid allocated for a file's contents: its errors (over the budget, or more than the machine
// could give) name the file, as every error about an input must (issue 18). Private to
// core/volumes' readers.
#include "dustdome/volumes/grid.h"

#include <filesystem>
#include <string>

namespace dustdome::volumes {

template <typename GridT>
GridT gridForFile(const std::filesystem::path& file, const GridDims& dims, const Box& box,
                  const MemoryBudget& budget, const std::string& what) {
    try {
        return GridT(dims, box, budget, what);
    } catch (const Error& e) {
        throw Error(file.string() + ": " + e.what());
    }
}

}  // namespace dustdome::volumes
