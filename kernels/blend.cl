/* strata — compositing one pixel's fragments: sorted (by the depth key, a draw-order table or
 * the BSP pieces' order: ST_ORDER_*), then blended front to back (fragments.cl raster_composite;
 * the exact pass, methods/abuffer.cl, does the same operations in registers). */
#ifndef STRATA_BLEND_CL
#define STRATA_BLEND_CL
#include "common.cl"

#define SORT_PRIVATE 64   /* pixels with at most this many fragments sort in private memory */

/* key_flags[key id]: setup_count's ST_FLAG_* of the key id's primitive. */
inline ulong order_of(ulong key, uint piece, uint mode, __global const ulong* table, __global const uint* key_flags) {
  if (mode == ST_ORDER_KEY) return key;
  if (mode == ST_ORDER_PIECE) return table[piece];
  uint id = (uint)key;
  return table[2 * (size_t)id + (key_flags[id] & ST_FLAG_BACK_FACING)];
}

/* Whether a fragment of order oi and key ki goes before one of order oj and key kj: by order,
 * and in ST_ORDER_PIECE fragments of equal order (a BSP node's coplanar pieces) by the key. */
inline int order_before(ulong oi, ulong ki, ulong oj, ulong kj, int pieces) {
  return oi < oj || (pieces && oi == oj && ki < kj);
}

/* The n fragments k[], c[] (and pieces pc[] in ST_ORDER_PIECE) of one pixel, sorted front first
 * and composited over the background: acc += T·c, T ·= 1 − α (the tint variant: T ·= t per
 * channel, c[] holding each fragment's colour, then its t: common.cl) — the operations of depth peeling,
 * in the same order, so the exact methods agree bit for bit. Deep pixels are sorted in place. */
inline float4 composite_pixel(__global ulong* k, __global float4* c, __global uint* pc, uint n, uint mode,
                              __global const ulong* table, __global const uint* key_flags, float4 background) {
  float4 acc = (float4)(0.0f);
  Transmit T = (Transmit)(1.0f);
  int pieces = mode == ST_ORDER_PIECE;
  if (n <= SORT_PRIVATE) {
    /* sort (order, index) pairs in private memory; read each colour once, in order */
    ulong ord[SORT_PRIVATE];
    uchar idx[SORT_PRIVATE];
    for (uint i = 0; i < n; ++i) {
      ulong ki = k[i], oi = order_of(ki, pieces ? pc[i] : 0, mode, table, key_flags);
      uint j = i;
      for (; j > 0 && order_before(oi, ki, ord[j - 1], k[idx[j - 1]], pieces); --j) {
        ord[j] = ord[j - 1];
        idx[j] = idx[j - 1];
      }
      ord[j] = oi;
      idx[j] = (uchar)i;
    }
    for (uint i = 0; i < n; ++i) {
#if ST_TINT
      float4 col = c[2 * (uint)idx[i]];
      acc += T * col;
      T *= c[2 * (uint)idx[i] + 1];
#else
      float4 col = c[idx[i]];
      acc += T * col;
      T *= 1.0f - col.w;
#endif
    }
  } else {
    for (uint i = 1; i < n; ++i) {
      ulong ki = k[i];
      uint qi = pieces ? pc[i] : 0;
      ulong oi = order_of(ki, qi, mode, table, key_flags);
#if ST_TINT
      float4 ci = c[2 * i], ti = c[2 * i + 1];
#else
      float4 ci = c[i];
#endif
      uint j = i;
      for (; j > 0 && order_before(oi, ki, order_of(k[j - 1], pieces ? pc[j - 1] : 0, mode, table, key_flags),
                                   k[j - 1], pieces);
           --j) {
        k[j] = k[j - 1];
#if ST_TINT
        c[2 * j] = c[2 * j - 2];
        c[2 * j + 1] = c[2 * j - 1];
#else
        c[j] = c[j - 1];
#endif
        if (pieces) pc[j] = pc[j - 1];
      }
      k[j] = ki;
#if ST_TINT
      c[2 * j] = ci;
      c[2 * j + 1] = ti;
#else
      c[j] = ci;
#endif
      if (pieces) pc[j] = qi;
    }
    for (uint i = 0; i < n; ++i) {
#if ST_TINT
      acc += T * c[2 * i];
      T *= c[2 * i + 1];
#else
      float4 col = c[i];
      acc += T * col;
      T *= 1.0f - col.w;
#endif
    }
  }
  return acc + T * background;
}
#endif
