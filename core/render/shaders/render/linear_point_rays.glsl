// The rays of a linear view (render/view.h: perspective images and cube faces) as the stars'
// point images need them (point_images.comp with LINEAR_VIEW, render/gpu_point_images.h): what a
// ray generator's file defines besides generateRay (fisheye/domemaster_rays.glsl), for a view
// whose direction is rayBasis · (u, v, 1). The CPU's twins are View::directionPastEdge,
// View::pixelSolidAngle and View::hasRay of a view without a generator. The directions are the
// world's (PointSetup::target is the world direction for a linear view): rayBasis need not be a
// rotation. parameters.x is |det rayBasis|.
uniform mat3 u_rayBasis;

// The direction through uv, in the world: the linear mapping goes on past the image's edge.
bool generateRayPastEdge(vec2 uv, vec4 parameters, out vec3 world) {
    vec3 local;
    generateRay(uv, parameters, local);  // render/rays.glsl: (u, v, 1)
    world = normalize(u_rayBasis * local);
    return true;
}
// dΩ / (du dv) at uv: for directions r(u, v) = M (u, v, 1), |det M| / |M (u, v, 1)|³
// (View::pixelSolidAngle).
float raySolidAngleDensity(vec2 uv, vec4 parameters) {
    float len = length(u_rayBasis * vec3(uv, 1.0));
    return parameters.x / (len * len * len);
}
// Every pixel of a linear view has a ray, fully covered.
bool rayAtPixel(ivec2 xy, ivec2 size) {
    return true;
}
float rayCoverage(ivec2 xy, ivec2 size, vec4 parameters) {
    return 1.0;
}
