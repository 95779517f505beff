#pragma once
// What a reconstruction writes (docs/reconstruct.md): the 2D maps and the model images as EXR,
// the revolved 3D dust and emission volumes as OpenVDB (volumes/volume_io.h), a show file that
// renders the nebula from other inclinations (paper 001 Fig. 12) and flies around it, and a
// plain-text report.
#include "dustdome/reconstruct/optimizer.h"
#include "dustdome/volumes/volume_io.h"

#include <filesystem>
#include <string>

namespace dustdome::reconstruct {

struct OutputOptions {
    int volumeResolution = 128;   // voxels along the longest edge of the volumes' box
    double parsecsPerUnit = 1.0;  // the map's extent (half the image's larger side) in pc
};

// The revolved volumes in the world frame of axisymmetric.h (camera at +Z looking down -Z sees
// the observed image): dust in tau_sct per pc (k_d d / scale), emission per pc (k_e g / scale,
// in all three channels; the show tints it).
volumes::Volume revolvedVolume(const Reconstruction& r, const OutputOptions& options);

// Writes into `dir`: gas_map.exr, dust_map.exr (channel Y; nr columns from the axis outward, nz
// rows from +z at the top), first_model.exr, visible_model.exr (the fitted images, channel Y),
// nebula.vdb, nebula_show.yaml and report.txt. Returns the report's text.
std::string writeOutputs(const std::filesystem::path& dir, const Reconstruction& r,
                         const OutputOptions& options);

// The report: pipeline, angles, scalars, losses and RMS, the loss profiles.
std::string reportText(const Reconstruction& r);

}  // namespace dustdome::reconstruct
