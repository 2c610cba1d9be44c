/* strata — kbuffer: the K nearest fragments per pixel kept sorted, the rest merged into the
 * farthest slot as they arrive (multi-layer alpha blending, Salvi & Vaidyanathan 2014): exact
 * while a pixel has at most K fragments. Each tile keeps its pixels' slots in private memory. */
#include "tile.cl"

#if ST_TINT
/* The tint variant's merge of a slot (front, its transmittance front_t) over what is behind it
 * (back, back_t): the alpha channel as without tint, acc += (1 − α)·back; the colour channels
 * through the front's transmittance, and the transmittances multiplied. */
#define KB_MERGE(front, front_t, back, back_t)                            \
  do {                                                                    \
    float4 f_ = (front), ft_ = (front_t);                                 \
    float4 m_ = f_ + (float4)(ft_.x, ft_.y, ft_.z, 1.0f - f_.w) * (back); \
    float4 mt_ = ft_ * (back_t);                                          \
    (front) = m_;                                                         \
    (front_t) = mt_;                                                      \
  } while (0)
#endif

/* Fragment (key k, premultiplied colour v; tinted, its transmittance vt) into pixel p's K slots:
 * inserted in key order; a full buffer first makes room by merging its two farthest. */
__attribute__((always_inline)) inline void kb_insert(ulong* key, float4* col, float4* tc, uchar* used, uint K, int p,
                                                     ulong k, float4 v, float4 vt) {
  uint n = used[p];
  if (n == K) {
    uint s = K - 1;
    if (k > key[s * 256 + p]) { /* the newcomer is the farthest: merge it behind slot K−1 */
#if ST_TINT
      KB_MERGE(col[s * 256 + p], tc[s * 256 + p], v, vt);
#else
      col[s * 256 + p] += (1.0f - col[s * 256 + p].w) * v;
#endif
      return;
    }
    if (K >= 2) {
#if ST_TINT
      KB_MERGE(col[(s - 1) * 256 + p], tc[(s - 1) * 256 + p], col[s * 256 + p], tc[s * 256 + p]);
#else
      float4 near_c = col[(s - 1) * 256 + p];
      col[(s - 1) * 256 + p] = near_c + (1.0f - near_c.w) * col[s * 256 + p];
#endif
      n = K - 1;
    } else { /* K == 1: the newcomer is nearer; the old one goes behind it */
#if ST_TINT
      float4 old_c = col[p], old_t = tc[p];
      col[p] = v;
      tc[p] = vt;
      KB_MERGE(col[p], tc[p], old_c, old_t);
#else
      col[p] = v + (1.0f - v.w) * col[p];
#endif
      key[p] = k;
      return;
    }
  }
  uint s = n;
  while (s > 0 && key[(s - 1) * 256 + p] > k) {
    key[s * 256 + p] = key[(s - 1) * 256 + p];
    col[s * 256 + p] = col[(s - 1) * 256 + p];
#if ST_TINT
    tc[s * 256 + p] = tc[(s - 1) * 256 + p];
#endif
    --s;
  }
  key[s * 256 + p] = k;
  col[s * 256 + p] = v;
#if ST_TINT
  tc[s * 256 + p] = vt;
#endif
  used[p] = (uchar)(n + 1);
}

/* A row's covered lanes (m) of one triangle into their pixels' slots: keys from the depths z and
 * key id, colours c (tinted: transmittances through `filter`). */
__attribute__((always_inline)) inline void kb_row(ulong* key, float4* col, float4* tc, uchar* used, uint K, int j, int16 m,
                                                  float16 z, Rgba16 c, uint key_id, float3 filter) {
  for (uint bits = lane_bits16(m); bits; bits &= bits - 1) {
    const int i = __builtin_ctz(bits);
    float4 v = (float4)(((float*)&c.r)[i], ((float*)&c.g)[i], ((float*)&c.b)[i], ((float*)&c.a)[i]);
#if ST_TINT
    float4 vt = tint_transmittance(v.w, filter);
#else
    float4 vt = (float4)(0.0f);
#endif
    kb_insert(key, col, tc, used, K, j * ST_TILE + i, depth_key(((float*)&z)[i], key_id), v, vt);
  }
}

__kernel void raster_kbuffer(__global const StSetupTri* tris, __global const uint* bins,
                             __global const uint* tile_start, uint tiles_x, int width, int height,
                             SHADE_INPUT_ARGS, float4 background, uint K, __global float4* image,
                             __global uint* tile_stats) {
  uint tile = get_global_id(0);
  int tx0 = (int)(tile % tiles_x) * ST_TILE, ty0 = (int)(tile / tiles_x) * ST_TILE;
  /* slot s of pixel p at [s * 256 + p]: depth key and premultiplied colour, nearest first */
  ulong key[ST_KBUFFER_MAX * ST_TILE * ST_TILE];
  float4 col[ST_KBUFFER_MAX * ST_TILE * ST_TILE];
#if ST_TINT
  /* and the slot's transmittance per colour channel (a merged slot's, the product of its
   * fragments'); the alpha channel's stays 1 − col.w as without tint */
  float4 tc[ST_KBUFFER_MAX * ST_TILE * ST_TILE];
#define KB_TC tc
#else
#define KB_TC ((float4*)0)
#endif
  uchar used[ST_TILE * ST_TILE];
  int16 cnt[ST_TILE];
  for (int p = 0; p < ST_TILE * ST_TILE; ++p) used[p] = 0;
  for (int j = 0; j < ST_TILE; ++j) cnt[j] = (int16)0;
  ShadeInputs in = SHADE_INPUTS_INIT;
  float16 px = convert_float16((int16)tx0 + LANES16) + 0.5f;
  BinWalk bw = bin_walk(tris, bins, tile_start, tile, tx0, ty0);
  for (;;) {
    /* a small record (tile.cl small_record) straight from its centres: the row path's keys and
     * colours (the same bits) into the slots */
    SmallRecord sr;
    while (next_small(&bw, &sr)) {
      if (!sr.covered) continue;
      __global const StSetupTri* t = bw.t;
      FlatColour fc = flat_colour(t, &in);
      float3 filter = tint_filter(t, &in);
      for (int dj = 0; dj < sr.h; ++dj) {
        int16 m;
        float16 z;
        if (!small_row(&sr, dj, &m, &z)) continue;
        const int j = sr.j0 + dj;
        cnt[j] -= m;
        kb_row(key, col, KB_TC, used, K, j, m, z, premultiplied_row(t, &fc, m, px, (float)(ty0 + j) + 0.5f, &in),
               key_id_of(t), filter);
      }
    }
    if (!next_covering(&bw)) break;
    __global const StSetupTri* t = bw.t;
    FlatColour fc = flat_colour(t, &in);
    PackedShade ps;
    int packed = packable(&fc) && pack_and_shade(t, &bw.c, tx0, ty0, &in, &ps);
    float3 filter = tint_filter(t, &in);
    for (int j = bw.c.j0; j <= bw.c.j1; ++j) {
      int16 m = cover_row(&bw.c);
      if (!any_lane(m)) continue;
      float16 z = depth_row(t, bw.zcol, ty0 + j);
      cnt[j] -= m;
      Rgba16 c = packed ? unpack_row(&ps, j) : premultiplied_row(t, &fc, m, px, (float)(ty0 + j) + 0.5f, &in);
      kb_row(key, col, KB_TC, used, K, j, m, z, c, key_id_of(t), filter);
    }
  }
  for (int j = 0; j < ST_TILE && ty0 + j < height; ++j) {
    size_t row = (size_t)(ty0 + j) * width + tx0;
    for (int i = 0; i < ST_TILE && tx0 + i < width; ++i) {
      int p = j * ST_TILE + i;
      float4 acc = (float4)(0.0f);
      Transmit T = (Transmit)(1.0f);
      for (uint s = 0; s < used[p]; ++s) {
        float4 v = col[s * 256 + p];
        acc += T * v;
#if ST_TINT
        float4 vt = tc[s * 256 + p];
        T *= (float4)(vt.x, vt.y, vt.z, 1.0f - v.w);
#else
        T *= 1.0f - v.w;
#endif
      }
      store_pixel(acc + T * background, image + row + i);
    }
  }
  stream_fence();
  write_coverage_stats(cnt, tile_stats + ST_TILE_STATS * tile);
#undef KB_TC
}
