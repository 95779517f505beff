// The rays of a linear view (render/view.h): perspective images and cube faces, direction
// rayBasis · (u, v, 1). A view with a RayGenerator replaces this file with its own, which defines
// the same function (GpuRenderer, gl::ShaderAliases).
bool generateRay(vec2 uv, vec4 parameters, out vec3 local) {
    local = vec3(uv, 1.0);
    return true;
}
