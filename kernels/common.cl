/* strata — helpers shared by every kernel. */
#ifndef STRATA_COMMON_CL
#define STRATA_COMMON_CL

#include "shared.h"

/* Results must match the scalar reference bit for bit: no contraction into fma. */
#pragma OPENCL FP_CONTRACT OFF

/* floor and round-to-nearest-even (rint in OpenCL's only rounding mode) as one rounding
 * instruction each, for scalars and vectors, where the compiler has clang's elementwise builtins
 * (PoCL's clang): PoCL's library versions are a conversion-and-compare sequence. Both are exact,
 * so every implementation gives their bits. */
#if defined(__has_builtin)
#if __has_builtin(__builtin_elementwise_floor) && __has_builtin(__builtin_elementwise_roundeven)
#define ST_FLOOR(x) __builtin_elementwise_floor(x)
#define ST_RINT(x) __builtin_elementwise_roundeven(x)
#endif
#endif
#ifndef ST_FLOOR
#define ST_FLOOR(x) floor(x)
#define ST_RINT(x) rint(x)
#endif

/* Floor division by a positive divisor (C's '/' truncates towards zero). */
inline long floor_div_l(long a, long d) {
  long q = a / d;
  return (a % d != 0 && a < 0) ? q - 1 : q;
}

/* A record's touch byte (binning.cl bin_count) when binning walks its tile span itself. */
#define ST_TOUCH_WALK 0x80u

/* The depth key of docs/rasterization.md §6: depth bits, then the key id (the source triangle's
 * canonical rank, not its index in the scene: so the key does not depend on the list's order). */
inline ulong depth_key(float z, uint key_id) { return ((ulong)as_uint(z) << 32) | (ulong)key_id; }

/* A setup triangle's key id and flags (they share StSetupTri::id_flags). */
inline uint key_id_of(__global const StSetupTri* t) { return t->id_flags >> ST_FLAG_BITS; }
inline uint flags_of(__global const StSetupTri* t) { return t->id_flags & ((1u << ST_FLAG_BITS) - 1u); }

/* Edge e of a setup record, from vertex e to vertex e + 1 (dx, dy in sub-pixels): its steps per
 * pixel, A = dy across and B = −dx down. */
inline void record_edge_steps(__global const StSetupTri* t, int e, long* A, long* B) {
  const int f = e == 2 ? 0 : e + 1;
  *A = (long)t->Y[f] - t->Y[e];
  *B = (long)t->X[e] - t->X[f];
}

/* Edge e's top-left bias: 0 on a top or left edge (dy > 0, or dy = 0 and dx < 0), else 1 (setup
 * keeps it in StSetupTri::centres). */
inline long record_edge_bias(__global const StSetupTri* t, int e) {
  return (t->centres >> (ST_EDGE_BIAS_SHIFT + e)) & 1u;
}

/* Edge e's value in sub-pixels at the centre of pixel (i, j), less its bias (steps A, B:
 * record_edge_steps): F − bias = dy·(256 i + 128 − X_e) − dx·(256 j + 128 − Y_e) − bias, with the
 * top-left rule's bias (record_edge_bias). Exact in 64 bits: vertices within the guard band
 * (|X|, |Y| < 2^23) and pixels below 2^13 keep every product below 2^48. */
inline long record_edge_subpixels(__global const StSetupTri* t, int e, long A, long B, long i, long j) {
  return A * (256 * i + 128 - t->X[e]) + B * (256 * j + 128 - t->Y[e]) - record_edge_bias(t, e);
}

/* The edge function of edge e at pixel (i, j): E = ⌊(F − bias) / 256⌋ (record_edge_subpixels; the
 * shift is arithmetic, a floor). The centre of (i, j) is covered iff E ≥ 0 for every edge, and
 * E(i, j) = E(0, 0) + A·i + B·j exactly (the steps are whole multiples of 256 inside the floor). */
inline long record_edge_at(__global const StSetupTri* t, int e, long A, long B, long i, long j) {
  return record_edge_subpixels(t, e, A, B, i, j) >> 8;
}

/* How far an edge's value at a pixel centre may rise at a sample position up to 8/16 pixel off it
 * (steps A, B; in the units of record_edge_at, rounded up): the slack with which the tile tests of
 * a multisample view keep every tile and row that reaches a sample (tile_cover_at, binning.cl
 * touched_row; setup.cl x_touch has it in vector lanes). */
inline long sample_slack(long A, long B) { return ((A < 0 ? -A : A) + (B < 0 ? -B : B) + 1) / 2 + 1; }

/* Window depth clamped to [0, 1], NaN to 0, so its bits order like its value. */
inline float clamp_depth(float z) { return z > 0.0f ? fmin(z, 1.0f) : 0.0f; }

#define LANES16 ((int16)(0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15))
#define LANES_UCHAR16 ((uchar16)(0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15))

/* Coloured transmission (docs/methods.md, "Coloured transmission"): the tint variant of the
 * program (-DST_TINT=1, built only for a scene with a tinted material) composites per channel.
 * A fragment of premultiplied colour c and alpha α lets through its transmittance
 * t = ((1 − α)·filter, 1 − α) — the filter Material::transmittance, the alpha channel's 1 − α as
 * without tint — and compositing is acc += T·c, T ·= t with T one float4 (T.w the alpha
 * channel's). With filter (1, 1, 1), (1 − α)·1 is 1 − α: the same bits as the plain program.
 * Transmit is the transmittance's type: one float, or float4 in the tint variant; fragment
 * lists keep ST_FRAG_VECS float4 a fragment (its colour, then in the tint variant t). */
#ifndef ST_TINT
#define ST_TINT 0
#endif
#if ST_TINT
typedef float4 Transmit;
#define ST_FRAG_VECS 2
#else
typedef float Transmit;
#define ST_FRAG_VECS 1
#endif

/* A fragment's transmittance t from its alpha and its material's filter. */
inline float4 tint_transmittance(float a, float3 filter) {
  float o = 1.0f - a;
  return (float4)(o * filter.x, o * filter.y, o * filter.z, o);
}

#endif
