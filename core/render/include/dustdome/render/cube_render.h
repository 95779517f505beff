#pragma once
// Rendering a cube map: each face that the output needs, and only the needed part of it.
#include "dustdome/image/cube_map.h"
#include "dustdome/render/cpu_renderer.h"
#include "dustdome/render/gpu_renderer.h"

#include <array>

namespace dustdome::render {

// Renders the faces of a cube map turned by cubeToCamera (see cubeFaceView), each limited to
// its region; faces with an empty region stay black. gpu == nullptr renders on the CPU.
image::CubeMap renderCube(const RenderScene& scene, const RenderCamera& camera,
                          const glm::dmat3& cubeToCamera, int faceSize,
                          const std::array<image::PixelRect, 6>& regions,
                          const MarchSettings& settings, GpuRenderer* gpu);

}  // namespace dustdome::render
