#version 450
#include "common/constants.glsl"
#include "common/helper_with_error.glsl"
layout(local_size_x = 1) in;
layout(std430, binding = 0) buffer Out { float v[]; };
void main() {
    v[0] = helper(PI);
    v[1] = still_undeclared;
}
