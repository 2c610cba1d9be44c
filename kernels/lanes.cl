/* strata — the device's vector width, as the kernels that hold state in registers use it.
 *
 * ST_ROW_W lanes: 16 on 512-bit vector units, 8 on 256-bit ones (the host passes -DST_ROW_W from
 * CL_DEVICE_NATIVE_VECTOR_WIDTH_FLOAT, or STRATA_VECTOR_WIDTH). The exact method composites a tile
 * row as 16 / ST_ROW_W segments of this many lanes; setup works on blocks of this many triangles.
 * Every lane does the same operations at either width: the same bits. */
#ifndef STRATA_LANES_CL
#define STRATA_LANES_CL
#include "common.cl"
#pragma OPENCL EXTENSION cl_khr_fp64 : enable

/* Whether any lane of a mask is set: on AVX one move of the lanes' sign bits to a scalar
 * (vmovmskps), elsewhere a reduction PoCL compiles to a few vector ors, where its any() tests the
 * lanes one by one. */
inline int any_lane8(int8 m) {
#if defined(__AVX__)
  return __builtin_ia32_movmskps256(as_float8(m)) != 0;
#else
  int4 b = m.lo | m.hi;
  int2 c = b.lo | b.hi;
  return (c.x | c.y) < 0;
#endif
}
inline int any_lane(int16 m) { return any_lane8(m.lo | m.hi); }
#define any_lane16 any_lane
/* Whether every lane of a mask is set. */
inline int all_lanes8(int8 m) {
#if defined(__AVX__)
  return __builtin_ia32_movmskps256(as_float8(m)) == 0xFF;
#else
  int4 b = m.lo & m.hi;
  int2 c = b.lo & b.hi;
  return (c.x & c.y) < 0;
#endif
}
inline int all_lanes16(int16 m) { return all_lanes8(m.lo & m.hi); }
/* The set lanes of a mask as bits (lane i: bit i), for a loop over just those lanes:
 *   for (uint b = lane_bits16(m); b; b &= b - 1) { int i = __builtin_ctz(b); ... }
 * where a loop over every lane with a test mispredicts on sparse masks (small triangles). */
inline uint lane_bits8(int8 m) {
#if defined(__AVX__)
  return (uint)__builtin_ia32_movmskps256(as_float8(m));
#else
  uint b = 0;
  for (int i = 0; i < 8; ++i) b |= (uint)(((int*)&m)[i] < 0) << i;
  return b;
#endif
}
inline uint lane_bits16(int16 m) { return lane_bits8(m.lo) | lane_bits8(m.hi) << 8; }

/* Eight float4 pixels (32 floats) to out. A whole group at a 32-byte aligned address is
 * streamed (non-temporal stores): the image is written once per frame and read next by the host
 * or another kernel, so fetching its lines into the cache before overwriting them (a normal
 * store's read for ownership) only doubles the traffic (an empty 1024 × 768 frame's tile pass:
 * half the time). A kernel that streams calls stream_fence once it has written its pixels. */
inline void store_pixels8(float8 a, float8 b, float8 c, float8 d, __global float* out) {
  if (((ulong)out & 31) == 0) {
    __global float8* o = (__global float8*)out;
    __builtin_nontemporal_store(a, o);
    __builtin_nontemporal_store(b, o + 1);
    __builtin_nontemporal_store(c, o + 2);
    __builtin_nontemporal_store(d, o + 3);
    return;
  }
  vstore8(a, 0, out);
  vstore8(b, 1, out);
  vstore8(c, 2, out);
  vstore8(d, 3, out);
}

/* One float4 pixel, streamed (as store_pixels8; a pixel is 16-byte aligned): for a kernel that
 * writes its tile's pixels one by one, row by row, so each row's lines are written whole. */
inline void store_pixel(float4 v, __global float4* out) { __builtin_nontemporal_store(v, out); }

/* Orders a work-item's streamed stores (store_pixels8, store_pixel) before whatever follows the
 * kernel: non-temporal stores are weakly ordered on x86. */
inline void stream_fence(void) {
#if defined(__SSE__)
  __builtin_ia32_sfence();
#endif
}

/* The first n pixels (all 8 when n ≥ 8, none when n ≤ 0: n counts those within the image) of
 * four channel vectors stored as float4s from out: two 4 × 4 transposes in registers (unpacks,
 * then pairs of pairs: single x86 shuffles), where a float4 built lane by lane takes an insert
 * per channel. A whole group goes through store_pixels8. */
inline void store_rgba8(float8 r, float8 g, float8 b, float8 a, __global float4* out, int n) {
  float8 t0 = (float8)(r.s0, g.s0, r.s1, g.s1, r.s4, g.s4, r.s5, g.s5);
  float8 t1 = (float8)(r.s2, g.s2, r.s3, g.s3, r.s6, g.s6, r.s7, g.s7);
  float8 t2 = (float8)(b.s0, a.s0, b.s1, a.s1, b.s4, a.s4, b.s5, a.s5);
  float8 t3 = (float8)(b.s2, a.s2, b.s3, a.s3, b.s6, a.s6, b.s7, a.s7);
  float8 p04 = (float8)(t0.s0, t0.s1, t2.s0, t2.s1, t0.s4, t0.s5, t2.s4, t2.s5); /* pixels 0 and 4 */
  float8 p15 = (float8)(t0.s2, t0.s3, t2.s2, t2.s3, t0.s6, t0.s7, t2.s6, t2.s7);
  float8 p26 = (float8)(t1.s0, t1.s1, t3.s0, t3.s1, t1.s4, t1.s5, t3.s4, t3.s5);
  float8 p37 = (float8)(t1.s2, t1.s3, t3.s2, t3.s3, t1.s6, t1.s7, t3.s6, t3.s7);
  if (n >= 8) {
    store_pixels8((float8)(p04.lo, p15.lo), (float8)(p26.lo, p37.lo), (float8)(p04.hi, p15.hi),
                  (float8)(p26.hi, p37.hi), (__global float*)out);
    return;
  }
  const float4 px[8] = {p04.lo, p15.lo, p26.lo, p37.lo, p04.hi, p15.hi, p26.hi, p37.hi};
  for (int i = 0; i < n; ++i) out[i] = px[i];
}
/* The same for 16 lanes (a tile row). */
inline void store_rgba16(float16 r, float16 g, float16 b, float16 a, __global float4* out, int n) {
  store_rgba8(r.lo, g.lo, b.lo, a.lo, out, n);
  store_rgba8(r.hi, g.hi, b.hi, a.hi, out + 8, n - 8);
}

#ifndef ST_ROW_W
#define ST_ROW_W 16
#endif
#if ST_ROW_W == 8
#define XF float8
#define XI int8
#define XU uint8
#define XD double8
#define X_(name) name##8
#define XLANES ((int8)(0, 1, 2, 3, 4, 5, 6, 7))
#define X_CONV_FLOAT convert_float8
#define X_CONV_INT convert_int8
#define X_CONV_DOUBLE convert_double8
#define X_CONV_UCHAR convert_uchar8
#define X_AS_UINT as_uint8
#define X_AS_INT as_int8
#define X_AS_FLOAT as_float8
/* base[at[i]] in lane i: loads inserted into a vector (a vector load of values just stored one by
 * one would stall on store forwarding) */
#define X_AT(i) base[at[i]]
inline float8 x_gather(__global const float* base, const uint* at) {
  return (float8)(X_AT(0), X_AT(1), X_AT(2), X_AT(3), X_AT(4), X_AT(5), X_AT(6), X_AT(7));
}
#define X_VLOAD vload8
#define X_VSTORE vstore8
/* Lanes 8h … 8h + 7 of a vector (h = 0 at this width). */
#define X_HALF8(v, h) (v)
#elif ST_ROW_W == 16
#define XF float16
#define XI int16
#define XU uint16
#define XD double16
#define X_(name) name##16
#define XLANES LANES16
#define X_CONV_FLOAT convert_float16
#define X_CONV_INT convert_int16
#define X_CONV_DOUBLE convert_double16
#define X_CONV_UCHAR convert_uchar16
#define X_AS_UINT as_uint16
#define X_AS_INT as_int16
#define X_AS_FLOAT as_float16
#define X_AT(i) base[at[i]]
inline float16 x_gather(__global const float* base, const uint* at) {
  return (float16)(X_AT(0), X_AT(1), X_AT(2), X_AT(3), X_AT(4), X_AT(5), X_AT(6), X_AT(7), X_AT(8), X_AT(9),
                   X_AT(10), X_AT(11), X_AT(12), X_AT(13), X_AT(14), X_AT(15));
}
#define X_VLOAD vload16
#define X_VSTORE vstore16
#define X_HALF8(v, h) ((h) ? (v).hi : (v).lo)
#else
#error "ST_ROW_W must be 8 or 16"
#endif
#undef X_AT

/* Eight records of four floats, q[0] … q[7], transposed: component c of record i in lane i of the
 * c-th vector. */
inline void x_transpose4_8(const float4* q, float8* x, float8* y, float8* z, float8* w) {
  *x = (float8)(q[0].x, q[1].x, q[2].x, q[3].x, q[4].x, q[5].x, q[6].x, q[7].x);
  *y = (float8)(q[0].y, q[1].y, q[2].y, q[3].y, q[4].y, q[5].y, q[6].y, q[7].y);
  *z = (float8)(q[0].z, q[1].z, q[2].z, q[3].z, q[4].z, q[5].z, q[6].z, q[7].z);
  *w = (float8)(q[0].w, q[1].w, q[2].w, q[3].w, q[4].w, q[5].w, q[6].w, q[7].w);
}
/* The records base[at[i]], transposed (16-byte loads and shuffles, not four loads a lane). */
inline void x_gather4_8(__global const float4* base, const uint* at, float8* x, float8* y, float8* z, float8* w) {
  const float4 q[8] = {base[at[0]], base[at[1]], base[at[2]], base[at[3]],
                       base[at[4]], base[at[5]], base[at[6]], base[at[7]]};
  x_transpose4_8(q, x, y, z, w);
}
/* The consecutive records base[0] … base[7], transposed (constant offsets: no index a lane). */
inline void x_rows4_8(__global const float4* base, float8* x, float8* y, float8* z, float8* w) {
  const float4 q[8] = {base[0], base[1], base[2], base[3], base[4], base[5], base[6], base[7]};
  x_transpose4_8(q, x, y, z, w);
}
#if ST_ROW_W == 8
#define x_gather4 x_gather4_8
#define x_rows4 x_rows4_8
#else
/* Two halves' transposed records as 16-lane vectors (lanes 0 … 7 from a, 8 … 15 from b). */
inline void x_join4(const float8* a, const float8* b, float16* x, float16* y, float16* z, float16* w) {
  *x = (float16)(a[0], b[0]);
  *y = (float16)(a[1], b[1]);
  *z = (float16)(a[2], b[2]);
  *w = (float16)(a[3], b[3]);
}
inline void x_gather4(__global const float4* base, const uint* at, float16* x, float16* y, float16* z, float16* w) {
  float8 a[4], b[4];
  x_gather4_8(base, at, &a[0], &a[1], &a[2], &a[3]);
  x_gather4_8(base, at + 8, &b[0], &b[1], &b[2], &b[3]);
  x_join4(a, b, x, y, z, w);
}
inline void x_rows4(__global const float4* base, float16* x, float16* y, float16* z, float16* w) {
  float8 a[4], b[4];
  x_rows4_8(base, &a[0], &a[1], &a[2], &a[3]);
  x_rows4_8(base + 8, &b[0], &b[1], &b[2], &b[3]);
  x_join4(a, b, x, y, z, w);
}
#endif

/* Lane i of a vector (in private memory). */
#define X_LANE_F(v, i) (((const float*)&(v))[i])
#define X_LANE_I(v, i) (((const int*)&(v))[i])
#define X_LANE_U(v, i) (((const uint*)&(v))[i])

#endif
