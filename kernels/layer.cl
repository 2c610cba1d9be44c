/* strata — the one-layer pass, one work-item per 16×16 tile (docs/rasterization.md §4): per
 * pixel the nearest fragment among those that compete, shaded. The opaque method is one such
 * pass, stipple one through a threshold pattern (methods/stipple.cl), depth peeling one a layer
 * (methods/peel.cl). */
#include "methods/stipple.cl"
#include "tile.cl"

/* The previous layer's depths and key ids over the tile (beyond everything outside the image). */
inline void load_previous_layer(__global const float* layer_z, __global const uint* layer_id, int tx0, int ty0,
                                int width, int height, float* pz, uint* pp) {
  for (int j = 0; j < ST_TILE; ++j)
    for (int i = 0; i < ST_TILE; ++i) {
      int x = tx0 + i, y = ty0 + j;
      size_t p = (size_t)y * width + x;
      int in_image = x < width && y < height;
      pz[j * ST_TILE + i] = in_image ? layer_z[p] : 2.0f;
      pp[j * ST_TILE + i] = in_image ? layer_id[p] : ST_NONE;
    }
}

/* Under-composites a row's winners (straight colour c, key ids `key`, depths z) into the
 * accumulator at `row`: acc += T·(c·α, α), T ·= 1 − α — the same operations, in the same order,
 * as compositing a sorted fragment list (blend.cl composite_pixel), so the results are
 * bit-identical — and records the layer. Returns the pixels that took a fragment; raises *max_t
 * to the transmittance left at them. */
inline uint under_row(Rgba16 c, uint16 key, float16 z, size_t row, int lanes, __global float4* acc,
                      __global Transmit* transmittance, __global float* layer_z, __global uint* layer_id, float* max_t
#if ST_TINT
                      , Rgba16 filter
#endif
) {
  uint won = 0;
  for (int i = 0; i < ST_TILE && i < lanes; ++i) {
    uint kid = ((uint*)&key)[i];
    if (kid == ST_NONE) continue;
    float a = ((float*)&c.a)[i];
    float4 col = (float4)(((float*)&c.r)[i] * a, ((float*)&c.g)[i] * a, ((float*)&c.b)[i] * a, a);
    Transmit T = transmittance[row + i];
    acc[row + i] += T * col;
#if ST_TINT
    T *= tint_transmittance(a, (float3)(((float*)&filter.r)[i], ((float*)&filter.g)[i], ((float*)&filter.b)[i]));
    transmittance[row + i] = T;
    *max_t = fmax(*max_t, fmax(fmax(T.x, T.y), fmax(T.z, T.w)));
#else
    T *= 1.0f - a;
    transmittance[row + i] = T;
    *max_t = fmax(*max_t, T);
#endif
    layer_z[row + i] = ((float*)&z)[i];
    layer_id[row + i] = kid;
    ++won;
  }
  return won;
}

/* One layer per pixel: the nearest fragment among those that compete (all of them, or only
 * those behind the previous layer when peeling, or only those a stipple pattern lets through),
 * then the winner is shaded and either written opaque or under-composited (depth peeling). */
__kernel void raster_layer(__global const StSetupTri* tris, __global const uint* bins,
                           __global const uint* tile_start, uint tiles_x, int width, int height,
                           SHADE_INPUT_ARGS, StLayerParams lp, __global float4* image,
                           __global Transmit* transmittance, __global float* layer_z, __global uint* layer_id,
                           __global ulong* nearest_key, __global uint* tile_stats) {
  uint tile = get_global_id(0);
  int tx0 = (int)(tile % tiles_x) * ST_TILE, ty0 = (int)(tile / tiles_x) * ST_TILE;
  float zbuf[ST_TILE * ST_TILE];
  uint ibuf[ST_TILE * ST_TILE];
  float pz[ST_TILE * ST_TILE]; /* the previous layer, when peeling */
  uint pp[ST_TILE * ST_TILE];  /* its key ids */
  int16 cnt[ST_TILE];
  for (int j = 0; j < ST_TILE; ++j) {
    vstore16((float16)2.0f, j, zbuf); /* farther than any clamped depth */
    vstore16((uint16)ST_NONE, j, ibuf);
    cnt[j] = (int16)0;
  }
  if (lp.peel != ST_PEEL_NONE) load_previous_layer(layer_z, layer_id, tx0, ty0, width, height, pz, pp);
  ShadeInputs in = SHADE_INPUTS_INIT;
  float16 px = convert_float16((int16)tx0 + LANES16) + 0.5f;
  BinWalk bw = bin_walk(tris, bins, tile_start, tile, tx0, ty0);
  while (next_covering(&bw)) {
    __global const StSetupTri* t = bw.t;
    StMaterial mt = materials[key_material[key_id_of(t)]];
    /* a textured material's alpha varies per pixel: the stipple threshold, or its alpha test
     * (which decides whether the fragment exists at all: a cut-out texel never occludes) */
    int tested = mt.alpha_cutoff >= 0.0f;
    int per_pixel = mt.texture != ST_NONE && (tested || lp.stipple != ST_STIPPLE_NONE);
    int cut = tested && !per_pixel && !(mt.a > 0.0f); /* untextured and cut everywhere */
    float alpha = lp.stipple != ST_STIPPLE_NONE ? mt.a : 1.0f;
#if ST_TINT
    /* stipple passes no colour: a tinted material lets through the pixels of its mean
     * transmittance, so its threshold is the opacity 1 − (1 − α)·mean(filter) (α itself for a
     * white filter: α + (1 − α)·0) */
    float3 filter = (float3)(mt.tr, mt.tg, mt.tb);
    float unfiltered = 1.0f - (filter.x + filter.y + filter.z) / 3.0f;
    alpha = lp.stipple != ST_STIPPLE_NONE ? alpha + (1.0f - alpha) * unfiltered : alpha;
#endif
    uint key_id = key_id_of(t);
    for (int j = bw.c.j0; j <= bw.c.j1; ++j) {
      int16 m = cover_row(&bw.c);
      if (!any_lane(m)) continue;
      cnt[j] -= m; /* mask lanes are −1 */
      if (per_pixel) {
        float16 a = base_points16(t, &mt, px + in.params.shade_dx,
                                  (float16)(((float)(ty0 + j) + 0.5f) + in.params.shade_dy), &in).a; /* as shade_points */
#if ST_TINT
        if (lp.stipple != ST_STIPPLE_NONE) a = a + (1.0f - a) * unfiltered;
#endif
        m &= lp.stipple != ST_STIPPLE_NONE ? isless(stipple_row(lp.stipple, tx0, ty0 + j, key_id), a)
                                            : isgreater(a, 0.0f);
      } else if (cut) {
        m = (int16)0;
      }
      float16 z = depth_row(t, bw.zcol, ty0 + j);
      if (lp.peel != ST_PEEL_NONE) {
        float16 prev_z = vload16(j, pz);
        int16 behind = isgreater(z, prev_z);
        if (lp.peel == ST_PEEL_KEY) behind |= isequal(z, prev_z) & ((uint16)key_id > vload16(j, pp));
        m &= behind;
      }
      if (lp.stipple != ST_STIPPLE_NONE && !per_pixel)
        m &= isless(stipple_row(lp.stipple, tx0, ty0 + j, key_id), alpha);
      float16 zb = vload16(j, zbuf);
      /* strict less in arrival (key-id) order is the key order: a later triangle at equal depth
       * has the larger key id */
      int16 win = m & isless(z, zb);
      vstore16(select(zb, z, win), j, zbuf);
      vstore16(select(vload16(j, ibuf), (uint16)bw.ti, win), j, ibuf);
    }
  }
  /* deferred shading, one row at a time */
  uint won = 0;
  float max_t = 0.0f;
  const Rgba16 bg = {(float16)lp.bg_r, (float16)lp.bg_g, (float16)lp.bg_b, (float16)lp.bg_a};
  for (int j = 0; j < ST_TILE && ty0 + j < height; ++j) {
    const int y = ty0 + j, lanes = width - tx0;
    uint16 ids = vload16(j, ibuf), key;
    Rgba16 c = shade_winners(tris, ids, px, (float)y + 0.5f, &in, bg, &key);
    size_t row = (size_t)y * width + tx0;
    float16 z = vload16(j, zbuf);
    if (lp.resolve == ST_RESOLVE_OPAQUE) {
      c.a = select(c.a, (float16)1.0f, ids != (uint16)ST_NONE); /* alpha ignored */
      store_rgba16(c.r, c.g, c.b, c.a, image + row, lanes);
    } else {
#if ST_TINT
      won += under_row(c, key, z, row, lanes, image, transmittance, layer_z, layer_id, &max_t,
                       filter_winners(tris, ids, &in));
#else
      won += under_row(c, key, z, row, lanes, image, transmittance, layer_z, layer_id, &max_t);
#endif
    }
    if (lp.write_keys)
      for (int i = 0; i < ST_TILE && i < lanes; ++i) {
        uint kid = ((uint*)&key)[i];
        nearest_key[row + i] = kid == ST_NONE ? ~0UL : depth_key(((float*)&z)[i], kid);
      }
  }
  stream_fence();
  __global uint* ts = tile_stats + ST_TILE_STATS * tile;
  write_coverage_stats(cnt, ts);
  ts[ST_TS_WON] = won;
  ts[ST_TS_MAX_T] = as_uint(max_t);
}
