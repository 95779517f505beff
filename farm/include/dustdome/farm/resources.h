#pragma once
// Default resource requests of a farm task, derived from the show (docs/farm.md "Resources").
// They are estimates meant to be safe, not tight; every one can be overridden on the command line.
#include "dustdome/scene/scene.h"

#include <cstdint>
#include <string>

namespace dustdome::farm {

struct ResourceEstimate {
    std::uint64_t memoryMiB = 0;  // --mem, a multiple of 256 MiB
    int cpus = 0;                 // --cpus-per-task
    int timeMinutes = 0;          // --time for one chunk, a multiple of 5 minutes
    std::string explanation;      // the terms of the formulas, for --dry-run and the script
};

// From the state at the chunk's first frame (the dome size, the dust grid, the stars, the
// quality) and the frames per task. volumeFileBytes: the size of the dust file for file sources
// (ignored for generated dust).
ResourceEstimate estimateResources(const scene::SceneState& state, std::int64_t framesPerChunk,
                                   std::uint64_t volumeFileBytes = 0);

// Slurm's time format from minutes: "M" below an hour, else "H:MM:00", "D-HH:MM:00".
std::string slurmTime(int minutes);

}  // namespace dustdome::farm
