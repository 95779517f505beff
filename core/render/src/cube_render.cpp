#include "dustdome/render/cube_render.h"

namespace dustdome::render {

image::CubeMap renderCube(const RenderScene& scene, const RenderCamera& camera,
                          const glm::dmat3& cubeToCamera, int faceSize,
                          const std::array<image::PixelRect, 6>& regions,
                          const MarchSettings& settings, GpuRenderer* gpu) {
    image::CubeMap cube(faceSize, {"R", "G", "B"});
    for (image::CubeFace f : image::k_cubeFaces) {
        const image::PixelRect& r = regions[std::size_t(f)];
        if (r.empty()) continue;  // model only what the frame requires
        View view = cubeFaceView(camera, cubeToCamera, f, faceSize);
        view.region = r;
        cube.face(f) = gpu ? gpu->render(scene, view, settings) : renderCpu(scene, view, settings);
    }
    return cube;
}

}  // namespace dustdome::render
