/* strata — compositing per pixel.
 *
 * composite_fragments: one work-item per tile sorts each pixel's fragments (insertion sort, in
 *   place) and composites them front to back over the background. The order is the depth key
 *   (the exact A-buffer) or a draw order from a table (painter's methods: `sorted`, `convex`,
 *   `bsp`), where table[2·prim + back_facing] gives each fragment's place, front first.
 * peel_init / finish_under: the accumulator of methods that composite layer by layer. */
#include "common.cl"

#define ST_ORDER_KEY 0u
#define SORT_PRIVATE 64 /* pixels with at most this many fragments sort in private memory */
#define ST_ORDER_TABLE 1u /* table[2·prim + back_facing] */
#define ST_ORDER_PIECE 2u /* table[the fragment's BSP piece] */

inline ulong order_of(ulong key, uint piece, uint mode, __global const ulong* table, __global const uint* prim_flags) {
  if (mode == ST_ORDER_KEY) return key;
  if (mode == ST_ORDER_PIECE) return table[piece];
  uint prim = (uint)key;
  return table[2 * (size_t)prim + (prim_flags[prim] & ST_FLAG_BACK_FACING)];
}

__kernel void composite_fragments(uint tiles_x, int width, int height, uint tile_first,
                                  __global const uint* pixel_count, __global const uint* pixel_offset,
                                  __global ulong* frag_key, __global float4* frag_color, uint mode,
                                  __global const ulong* table, __global const uint* prim_flags,
                                  __global uint* frag_piece, float4 background, __global float4* image) {
  uint tile = tile_first + get_global_id(0);
  int tx0 = (int)(tile % tiles_x) * ST_TILE, ty0 = (int)(tile / tiles_x) * ST_TILE;
  for (int y = ty0; y < min(ty0 + ST_TILE, height); ++y) {
    for (int x = tx0; x < min(tx0 + ST_TILE, width); ++x) {
      size_t p = (size_t)y * width + x;
      uint n = pixel_count[p], base = pixel_offset[p];
      __global ulong* k = frag_key + base;
      __global float4* c = frag_color + base;
      __global uint* pc = frag_piece + (mode == ST_ORDER_PIECE ? base : 0);
      float4 acc = (float4)(0.0f);
      float T = 1.0f;
      if (n <= SORT_PRIVATE) {
        /* sort (order, index) pairs in private memory; read each colour once, in order */
        ulong ord[SORT_PRIVATE];
        uchar idx[SORT_PRIVATE];
        for (uint i = 0; i < n; ++i) {
          ulong oi = order_of(k[i], mode == ST_ORDER_PIECE ? pc[i] : 0, mode, table, prim_flags);
          uint j = i;
          for (; j > 0 && ord[j - 1] > oi; --j) {
            ord[j] = ord[j - 1];
            idx[j] = idx[j - 1];
          }
          ord[j] = oi;
          idx[j] = (uchar)i;
        }
        for (uint i = 0; i < n; ++i) {
          float4 col = c[idx[i]];
          acc += T * col;
          T *= 1.0f - col.w;
        }
      } else {
        /* deep pixels: insertion sort in place */
        int pieces = mode == ST_ORDER_PIECE;
        for (uint i = 1; i < n; ++i) {
          ulong ki = k[i];
          uint qi = pieces ? pc[i] : 0;
          ulong oi = order_of(ki, qi, mode, table, prim_flags);
          float4 ci = c[i];
          uint j = i;
          for (; j > 0 && order_of(k[j - 1], pieces ? pc[j - 1] : 0, mode, table, prim_flags) > oi; --j) {
            k[j] = k[j - 1];
            c[j] = c[j - 1];
            if (pieces) pc[j] = pc[j - 1];
          }
          k[j] = ki;
          c[j] = ci;
          if (pieces) pc[j] = qi;
        }
        for (uint i = 0; i < n; ++i) {
          float4 col = c[i];
          acc += T * col;
          T *= 1.0f - col.w;
        }
      }
      image[p] = acc + T * background;
    }
  }
}

/* Empty accumulator, full transmittance, and a previous layer in front of everything. */
__kernel void peel_init(uint pixels, __global float4* acc, __global float* transmittance, __global float* layer_z,
                        __global uint* layer_prim) {
  uint p = get_global_id(0);
  if (p >= pixels) return;
  acc[p] = (float4)(0.0f);
  transmittance[p] = 1.0f;
  layer_z[p] = -1.0f;
  layer_prim[p] = 0;
}

/* What is left to see through goes to the background. */
__kernel void finish_under(uint pixels, __global float4* acc, __global const float* transmittance,
                           float4 background) {
  uint p = get_global_id(0);
  if (p >= pixels) return;
  acc[p] += transmittance[p] * background;
}

/* The machine's streaming bound for compositing: `layers` premultiplied colours per pixel,
 * stored layer after layer, read once in order and blended front to back — what an ideal
 * compositor of presorted fragments costs (memory bandwidth, no sorting, no rasterization). */
__kernel void stream_blend(__global const float4* layers_in, uint pixels, uint layers, float4 background,
                           __global float4* out) {
  uint p = get_global_id(0);
  if (p >= pixels) return;
  float4 acc = (float4)(0.0f);
  float T = 1.0f;
  for (uint l = 0; l < layers; ++l) {
    float4 c = layers_in[(size_t)l * pixels + p];
    acc += T * c;
    T *= 1.0f - c.w;
  }
  out[p] = acc + T * background;
}
