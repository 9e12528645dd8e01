// Arithmetic precision of the built-in shaders: `real` is float (fp32, the default), double (fp64) or
// float16_t (fp16), chosen by the host with PRECISION_FP64 / PRECISION_FP16 ([render] precision).
// Uniforms, vertex inputs and varyings stay float32 (lavapipe cannot pass fp16 between stages, and a
// double fragment input would have to be flat): values are converted to `real` where the arithmetic
// starts and back to float where it ends. GLSL has no double pow, so fp64 takes pow in float32 (REAL_POW).
#if defined(PRECISION_FP64)
#define real double
#define real3 dvec3
#define real4 dvec4
#define real3x3 dmat3
#define real4x4 dmat4
#define REAL_POW(x, y) double(pow(float(x), float(y)))
#elif defined(PRECISION_FP16)
#extension GL_EXT_shader_explicit_arithmetic_types_float16 : require
#define real float16_t
#define real3 f16vec3
#define real4 f16vec4
#define real3x3 f16mat3
#define real4x4 f16mat4
#define REAL_POW(x, y) pow(x, y)
#else
#define real float
#define real3 vec3
#define real4 vec4
#define real3x3 mat3
#define real4x4 mat4
#define REAL_POW(x, y) pow(x, y)
#endif
