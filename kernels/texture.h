/* strata — texture sampling: trilinear (bilinear within the two nearest mip levels), the level
 * from the texture coordinates' derivatives, glTF's wrap modes, sRGB decoding before filtering
 * (docs/textures.md).
 *
 * Plain C, compiled by the kernels (OpenCL C, one lane at a time) and by the host's ray tracer
 * (C++), so that both sample a texture with the same operations: given the same coordinates and
 * derivatives they return the same bits. Contraction into fused multiply-adds is off inside
 * every function here for that reason (the host is compiled without FMA). Needs shared.h. */
#ifndef STRATA_TEXTURE_H
#define STRATA_TEXTURE_H

#ifdef __OPENCL_C_VERSION__
#define ST_GLOBAL __global
#define ST_FP_CONTRACT_OFF _Pragma("OPENCL FP_CONTRACT OFF")
#define ST_FLOOR(x) floor(x)
#define ST_FMIN(a, b) fmin(a, b)
#define ST_FMAX(a, b) fmax(a, b)
#define ST_AS_UINT(x) as_uint(x)
#define ST_AS_FLOAT(x) as_float(x)
#else
#include <cmath>
#include <cstring>
#define ST_GLOBAL
#define ST_FP_CONTRACT_OFF /* the including file is compiled with -ffp-contract=off */
#define ST_FLOOR(x) std::floor(x)
#define ST_FMIN(a, b) std::fmin(a, b)
#define ST_FMAX(a, b) std::fmax(a, b)
inline st_u32 st_as_uint(float f) {
  st_u32 u;
  std::memcpy(&u, &f, 4);
  return u;
}
inline float st_as_float(st_u32 u) {
  float f;
  std::memcpy(&f, &u, 4);
  return f;
}
#define ST_AS_UINT(x) st_as_uint(x)
#define ST_AS_FLOAT(x) st_as_float(x)
#endif

/* Texel index i brought into [0, n) by a wrap mode (|i| < 2^25, n <= 16384). */
inline st_i32 st_wrap(st_i32 i, st_i32 n, st_u32 mode) {
  if (mode == ST_TEX_WRAP_CLAMP) return i < 0 ? 0 : (i >= n ? n - 1 : i);
  if (mode == ST_TEX_WRAP_MIRROR) {
    st_i32 p = 2 * n, m = i % p;
    if (m < 0) m += p;
    return m < n ? m : p - 1 - m;
  }
  st_i32 m = i % n;
  return m < 0 ? m + n : m;
}

/* log2 x for finite x > 0 (the level of detail): the exponent, and ln of the mantissa folded into
 * [√½, √2) as 2·atanh s, s = (m − 1)/(m + 1), to s^7 (|s| ≤ 0.172: error below 1e-6). */
inline float st_log2(float x) {
  ST_FP_CONTRACT_OFF
  st_u32 bits = ST_AS_UINT(x);
  st_i32 e = (st_i32)((bits >> 23) & 0xFFu) - 127;
  float m = ST_AS_FLOAT((bits & 0x007FFFFFu) | 0x3F800000u);
  if (m > 1.41421356f) {
    m = m * 0.5f;
    e += 1;
  }
  float s = (m - 1.0f) / (m + 1.0f), s2 = s * s;
  float ln_m = 2.0f * s * (1.0f + s2 * (1.0f / 3 + s2 * (1.0f / 5 + s2 * (1.0f / 7))));
  return (float)e + ln_m * 1.44269504f;
}

/* One level's bilinear sample at texture coordinates (s, t): straight linear RGBA into out. */
inline void st_bilinear(const ST_GLOBAL StTexture* tx, const ST_GLOBAL st_u32* texels, const ST_GLOBAL float* decode,
                        st_u32 level, float s, float t, float* out) {
  ST_FP_CONTRACT_OFF
  st_i32 w = tx->width >> level, h = tx->height >> level;
  if (w < 1) w = 1;
  if (h < 1) h = 1;
  /* texel space, centres at half-integers; clamped so that the conversion is defined (NaN
   * becomes the lower bound) */
  float x = ST_FMIN(ST_FMAX(s * (float)w - 0.5f, -16777216.0f), 16777216.0f);
  float y = ST_FMIN(ST_FMAX(t * (float)h - 0.5f, -16777216.0f), 16777216.0f);
  float x0f = ST_FLOOR(x), y0f = ST_FLOOR(y);
  float fx = x - x0f, fy = y - y0f;
  st_i32 x0 = (st_i32)x0f, y0 = (st_i32)y0f;
  st_u32 ws = tx->flags & 3u, wt = (tx->flags >> 2) & 3u;
  st_i32 xa = st_wrap(x0, w, ws), xb = st_wrap(x0 + 1, w, ws);
  st_i32 ya = st_wrap(y0, h, wt), yb = st_wrap(y0 + 1, h, wt);
  const ST_GLOBAL st_u32* lv = texels + tx->offset[level];
  st_u32 q[4];
  q[0] = lv[(size_t)ya * (size_t)w + (size_t)xa];
  q[1] = lv[(size_t)ya * (size_t)w + (size_t)xb];
  q[2] = lv[(size_t)yb * (size_t)w + (size_t)xa];
  q[3] = lv[(size_t)yb * (size_t)w + (size_t)xb];
  const ST_GLOBAL float* colour = decode + ((tx->flags & ST_TEX_SRGB) ? 0 : 256);
  const ST_GLOBAL float* linear = decode + 256;
  float wq[4];
  wq[0] = (1.0f - fx) * (1.0f - fy);
  wq[1] = fx * (1.0f - fy);
  wq[2] = (1.0f - fx) * fy;
  wq[3] = fx * fy;
  for (int c = 0; c < 4; ++c) {
    const ST_GLOBAL float* table = c < 3 ? colour : linear;
    float v = 0.0f;
    for (int k = 0; k < 4; ++k) v = v + wq[k] * table[(q[k] >> (8 * c)) & 0xFFu];
    out[c] = v;
  }
}

/* Trilinear sample of texture tx at (s, t) whose derivatives along the image's x and y are
 * (dsdx, dtdx) and (dsdy, dtdy): the level of detail is λ = log2 ρ with ρ the longer of the two
 * derivative vectors in level-0 texels (OpenGL's scale factor), clamped to [0, levels − 1];
 * below 0 (magnified) level 0 alone. Straight linear RGBA into out; non-finite inputs give
 * finite texel values. */
inline void st_texture_sample(const ST_GLOBAL StTexture* tx, const ST_GLOBAL st_u32* texels,
                              const ST_GLOBAL float* decode, float s, float t, float dsdx, float dtdx, float dsdy,
                              float dtdy, float* out) {
  ST_FP_CONTRACT_OFF
  float w = (float)tx->width, h = (float)tx->height;
  float ax = dsdx * w, ay = dtdx * h, bx = dsdy * w, by = dtdy * h;
  float r2 = ST_FMAX(ax * ax + ay * ay, bx * bx + by * by);
  float top = (float)(tx->levels - 1);
  float lambda = 0.0f;
  if (r2 > 1.0f) lambda = r2 <= 3.0e38f ? 0.5f * st_log2(r2) : top; /* NaN stays 0 */
  lambda = ST_FMIN(lambda, top);
  st_u32 l0 = (st_u32)lambda;
  float f = lambda - (float)l0;
  st_bilinear(tx, texels, decode, l0, s, t, out);
  if (f > 0.0f) {
    float o1[4];
    st_bilinear(tx, texels, decode, l0 + 1, s, t, o1);
    for (int c = 0; c < 4; ++c) out[c] = out[c] + f * (o1[c] - out[c]);
  }
}

#endif
