/* strata — texture sampling (docs/textures.md): what the kernels and the host share. The
 * sample itself is texture_sample.inc.cl, written once for any number of lanes: the kernels
 * instantiate it at their row widths (shade_row.inc.cl), the host here at one lane (the ray
 * tracer: host/texture.cpp), so that both sample a texture with the same operations: given the
 * same coordinates and derivatives they return the same bits. Needs shared.h. */
#ifndef STRATA_TEXTURE_H
#define STRATA_TEXTURE_H

#ifdef __OPENCL_C_VERSION__
#define ST_GLOBAL __global
#define ST_FP_CONTRACT_OFF _Pragma("OPENCL FP_CONTRACT OFF")
#else
#include <cmath>
#include <cstring>
#define ST_GLOBAL
#define ST_FP_CONTRACT_OFF /* the including file is compiled with -ffp-contract=off */

inline st_u32 st_as_u(float f) {
  st_u32 u;
  std::memcpy(&u, &f, 4);
  return u;
}
inline st_u32 st_as_u(st_i32 i) { return static_cast<st_u32>(i); }
inline st_i32 st_as_i(st_u32 u) {
  st_i32 i;
  std::memcpy(&i, &u, 4);
  return i;
}
inline float st_as_f(st_u32 u) {
  float f;
  std::memcpy(&f, &u, 4);
  return f;
}

#define T_(name) name##1
#define T_F float
#define T_I st_i32
#define T_U st_u32
#define T_SEL(c, a, b) ((c) ? (a) : (b))
#define T_FLOOR(x) std::floor(x)
#define T_FMIN(a, b) std::fmin(a, b)
#define T_FMAX(a, b) std::fmax(a, b)
#define T_TO_I(x) static_cast<st_i32>(x)
#define T_TO_F(x) static_cast<float>(x)
#define T_AS_U(x) st_as_u(x)
#define T_AS_I(x) st_as_i(x)
#define T_AS_F(x) st_as_f(x)
#define T_GATHER_U(p, i) ((p)[i])
#define T_GATHER_F(p, i) ((p)[i])
#define T_GATHER_U4(p, i, out) \
  do {                         \
    (out)[0] = (p)[(i)];       \
    (out)[1] = (p)[(i) + 1];   \
    (out)[2] = (p)[(i) + 2];   \
    (out)[3] = (p)[(i) + 3];   \
  } while (0)
#define T_ANY(c) (c)
#define T_ALL(c) (c)
#define T_FIRST(x) (x)
#define T_SPLAT_U(x) static_cast<st_u32>(x)
#define T_SPLAT_F(x) static_cast<float>(x)
#define T_SPLAT_I(x) static_cast<st_i32>(x)
#include "texture_sample.inc.cl"
#endif

#endif
