// The common subset of GLSL and C++ (STYLE.md "One definition, two back ends"): a formula or a
// constant that the GPU and the CPU must agree on is written once, in a file that both include.
// GLSL compiles it in float, C++ in double (the including .cpp file brings <cmath>, glm and
// `using` declarations for the functions, inside a namespace of its own). Each shared file has
// an include guard, so that C++ may include it more than once; the GLSL assembler pastes each
// file once anyway (gl/shader.h).
#ifndef DUSTDOME_COMMON_SHARED
#define DUSTDOME_COMMON_SHARED
#ifdef __cplusplus
#define DD_REAL double
#define DD_UINT std::uint32_t
#define DD_VEC2 glm::dvec2
#define DD_VEC3 glm::dvec3
#define DD_OUT(T) T&
#define DD_CONST inline constexpr double
#define DD_FUNC inline
#define DD_ATAN2(y, x) std::atan2(y, x)
// The relative size of a rounding error in DD_REAL arithmetic, for tolerances at boundaries.
#define DD_ROUNDING 1e-12
#else
#define DD_REAL float
#define DD_UINT uint
#define DD_VEC2 vec2
#define DD_VEC3 vec3
#define DD_OUT(T) out T
#define DD_CONST const float
#define DD_FUNC
#define DD_ATAN2(y, x) atan(y, x)
#define DD_ROUNDING 1e-6
#endif
#endif
