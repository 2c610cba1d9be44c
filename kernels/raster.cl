/* strata — per-tile rasterization. One work-item owns one 16×16 tile: it walks the tile's bin
 * (primitive order) and evaluates each row of 16 pixels as one int16/float16 vector, with
 * select instead of branches, so PoCL emits wide SIMD code (docs/rasterization.md §4).
 *
 * raster_layer:   the nearest competing fragment per pixel, shaded: the opaque method, one pass of
 *                 depth peeling, screen-door stipple.
 * raster_count:   fragments per pixel and per tile (the count pass of the fragment buffer).
 * raster_fill:    every fragment's key and shaded colour, per pixel in primitive order, at
 *                 offsets from the scanned counts: storage is exactly the scene's fragments. */
#include "shade.cl"

/* One triangle's coverage of one tile: per edge the row-start value and the per-lane steps.
 * Edges that contain the whole tile are replaced by an always-true edge, so every value kept
 * here fits in 32 bits (an edge crossing the tile is within 15·(|A|+|B|) < 2^29 of zero). */
typedef struct {
  int16 ea[3];
  int erow[3];
  int eb[3];
  int16 colmask;
  int j0, j1;
} TileCover;

inline int tile_cover(__global const StSetupTri* t, int tx0, int ty0, TileCover* c) {
  int x0 = max(t->bbox[0] - tx0, 0), x1 = min(t->bbox[2] - tx0, ST_TILE - 1);
  c->j0 = max(t->bbox[1] - ty0, 0);
  c->j1 = min(t->bbox[3] - ty0, ST_TILE - 1);
  if (x0 > x1 || c->j0 > c->j1) return 0;
  c->colmask = (LANES16 >= x0) & (LANES16 <= x1);
  long rows = c->j1 - c->j0;
  for (int e = 0; e < 3; ++e) {
    long A = t->A[e], B = t->B[e];
    long k = t->K[e] + A * tx0 + B * (ty0 + c->j0);
    long kmin = k + min(A, 0L) * (ST_TILE - 1) + min(B, 0L) * rows;
    long kmax = k + max(A, 0L) * (ST_TILE - 1) + max(B, 0L) * rows;
    if (kmax < 0) return 0;
    if (kmin >= 0) {
      c->ea[e] = (int16)0;
      c->erow[e] = 0;
      c->eb[e] = 0;
    } else {
      c->ea[e] = (int)A * LANES16;
      c->erow[e] = (int)k;
      c->eb[e] = (int)B;
    }
  }
  return 1;
}

/* Coverage mask of the next row (all ones where covered); advances to the row below. */
inline int16 cover_row(TileCover* c) {
  int16 m = c->colmask & ((int16)c->erow[0] + c->ea[0] >= 0) & ((int16)c->erow[1] + c->ea[1] >= 0) &
            ((int16)c->erow[2] + c->ea[2] >= 0);
  c->erow[0] += c->eb[0];
  c->erow[1] += c->eb[1];
  c->erow[2] += c->eb[2];
  return m;
}

/* Window depth of one tile row for the lanes' pixel centres. */
inline float16 depth_row(__global const StSetupTri* t, float16 zcol, int py) {
  float16 z = zcol + t->zy * (((float)py + 0.5f) - t->oy);
  return select((float16)0.0f, fmin(z, 1.0f), isgreater(z, 0.0f));
}

/* z0 + zx·(x − ox) for the tile's 16 pixel-centre columns. */
inline float16 depth_columns(__global const StSetupTri* t, int tx0) {
  float16 px = convert_float16((int16)tx0 + LANES16) + 0.5f;
  return t->z0 + t->zx * (px - t->ox);
}

/* Per tile: fragments, the largest per-pixel count, pixels with a fragment (ST_TS_*). Lanes
 * outside the image never count (the bounding boxes are clamped to it). */
inline void write_coverage_stats(const int16* cnt, __global uint* out) {
  int16 sum = (int16)0, mx = (int16)0, covered = (int16)0;
  for (int j = 0; j < ST_TILE; ++j) {
    sum += cnt[j];
    mx = max(mx, cnt[j]);
    covered -= cnt[j] > 0;
  }
  uint s = 0, m = 0, c = 0;
  for (int i = 0; i < ST_TILE; ++i) {
    s += (uint)((const int*)&sum)[i];
    m = max(m, (uint)((const int*)&mx)[i]);
    c += (uint)((const int*)&covered)[i];
  }
  out[ST_TS_FRAGMENTS] = s;
  out[ST_TS_MAX_COUNT] = m;
  out[ST_TS_COVERED] = c;
}

/* Screen-door thresholds: a fragment survives where its alpha exceeds the pattern's value.
 * Ordered patterns have n² cells, thresholds (rank + ½)/n², so n² + 1 levels of coverage. */
inline float16 stipple_row(uint pattern, int tx0, int y, uint prim) {
  if (pattern == ST_STIPPLE_RANDOM) {
    /* an integer hash of (x, y, primitive): surfaces of equal alpha get independent masks */
    uint16 h = convert_uint16((int16)tx0 + LANES16) * 0x9E3779B1u ^ (uint16)((uint)y * 0x85EBCA77u) ^
               (uint16)(prim * 0xC2B2AE3Du);
    h ^= h >> 16;
    h *= 0x7FEB352Du;
    h ^= h >> 15;
    h *= 0x846CA68Bu;
    h ^= h >> 16;
    return convert_float16(h >> 8) * (1.0f / 16777216.0f);
  }
  int16 x = (int16)tx0 + LANES16;
  int16 rank;
  float n2;
  if (pattern == ST_STIPPLE_CHECKER) {
    rank = (x + (int16)y) & 1;
    n2 = 2.0f;
  } else {
    /* the Bayer matrix by bit interleaving: M(x, y) = reverse-interleave(x ^ y, y) */
    int bits = pattern == ST_STIPPLE_BAYER4 ? 2 : 3;
    int16 xv = x ^ (int16)y, yv = (int16)y;
    rank = (int16)0;
    for (int b = 0; b < bits; ++b) {
      rank = (rank << 2) | (((xv >> b) & 1) << 1) | ((yv >> b) & 1);
    }
    n2 = (float)(1 << (2 * bits));
  }
  return (convert_float16(rank) + 0.5f) / n2;
}

#define SHADE_INPUT_ARGS                                                                        \
  __global const float *positions, __global const float *normals, __global const uint *tri_material, \
      __global const StMaterial *materials, __global const StLight *lights, StShadeParams params
#define SHADE_INPUTS_INIT {positions, normals, tri_material, materials, lights, params}

/* One layer per pixel: the nearest fragment among those that compete (all of them, or only
 * those behind the previous layer when peeling, or only those a stipple pattern lets through),
 * then the winner is shaded and either written opaque or under-composited (depth peeling). */
__kernel void raster_layer(__global const StSetupTri* tris, __global const uint* bins,
                           __global const uint* tile_start, uint tiles_x, int width, int height,
                           SHADE_INPUT_ARGS, StLayerParams lp, __global float4* image,
                           __global float* transmittance, __global float* layer_z, __global uint* layer_prim,
                           __global ulong* nearest_key, __global uint* tile_stats) {
  uint tile = get_global_id(0);
  int tx0 = (int)(tile % tiles_x) * ST_TILE, ty0 = (int)(tile / tiles_x) * ST_TILE;
  float zbuf[ST_TILE * ST_TILE];
  uint ibuf[ST_TILE * ST_TILE];
  float pz[ST_TILE * ST_TILE]; /* the previous layer, when peeling */
  uint pp[ST_TILE * ST_TILE];
  int16 cnt[ST_TILE];
  for (int j = 0; j < ST_TILE; ++j) {
    vstore16((float16)2.0f, j, zbuf); /* farther than any clamped depth */
    vstore16((uint16)ST_NONE, j, ibuf);
    cnt[j] = (int16)0;
    if (lp.peel != ST_PEEL_NONE) {
      for (int i = 0; i < ST_TILE; ++i) {
        int x = tx0 + i, y = ty0 + j;
        size_t p = (size_t)y * width + x;
        int in_image = x < width && y < height;
        pz[j * ST_TILE + i] = in_image ? layer_z[p] : 2.0f;
        pp[j * ST_TILE + i] = in_image ? layer_prim[p] : ST_NONE;
      }
    }
  }
  __global const StMaterial* mats = materials;
  for (uint b = tile_start[tile]; b < tile_start[tile + 1]; ++b) {
    uint ti = bins[b];
    __global const StSetupTri* t = tris + ti;
    TileCover c;
    if (!tile_cover(t, tx0, ty0, &c)) continue;
    float16 zcol = depth_columns(t, tx0);
    float alpha = lp.stipple != ST_STIPPLE_NONE ? mats[tri_material[t->prim]].a : 1.0f;
    for (int j = c.j0; j <= c.j1; ++j) {
      int16 m = cover_row(&c);
      if (!any(m)) continue;
      cnt[j] -= m; /* mask lanes are −1 */
      float16 z = depth_row(t, zcol, ty0 + j);
      if (lp.peel != ST_PEEL_NONE) {
        float16 prev_z = vload16(j, pz);
        int16 behind = isgreater(z, prev_z);
        if (lp.peel == ST_PEEL_KEY) behind |= isequal(z, prev_z) & ((uint16)t->prim > vload16(j, pp));
        m &= behind;
      }
      if (lp.stipple != ST_STIPPLE_NONE) m &= isless(stipple_row(lp.stipple, tx0, ty0 + j, t->prim), alpha);
      float16 zb = vload16(j, zbuf);
      /* strict less in primitive order is the key order: a later primitive at equal depth
       * has the larger id */
      int16 win = m & isless(z, zb);
      vstore16(select(zb, z, win), j, zbuf);
      vstore16(select(vload16(j, ibuf), (uint16)ti, win), j, ibuf);
    }
  }
  /* Deferred shading, one row at a time: each distinct triangle of the row is shaded once for
   * all 16 lanes and its covered lanes are kept. */
  ShadeInputs in = SHADE_INPUTS_INIT;
  float16 px = convert_float16((int16)tx0 + LANES16) + 0.5f;
  uint won = 0;
  float max_t = 0.0f;
  for (int j = 0; j < ST_TILE && ty0 + j < height; ++j) {
    int y = ty0 + j;
    uint16 ids = vload16(j, ibuf);
    Rgba16 c = {(float16)lp.bg_r, (float16)lp.bg_g, (float16)lp.bg_b, (float16)lp.bg_a};
    uint16 prim = (uint16)ST_NONE;
    int16 remaining = ids != (uint16)ST_NONE;
    while (any(remaining)) {
      uint id = ST_NONE;
      for (int i = 0; i < ST_TILE && id == ST_NONE; ++i)
        if (((int*)&remaining)[i]) id = ((uint*)&ids)[i];
      int16 lanes = remaining & (ids == (uint16)id);
      __global const StSetupTri* t = tris + id;
      Rgba16 s = shade_row(t, px, (float)y + 0.5f, &in);
      c.r = select(c.r, s.r, lanes);
      c.g = select(c.g, s.g, lanes);
      c.b = select(c.b, s.b, lanes);
      c.a = select(c.a, lp.resolve == ST_RESOLVE_OPAQUE ? (float16)1.0f : s.a, lanes);
      prim = select(prim, (uint16)t->prim, lanes);
      remaining &= ~lanes;
    }
    size_t row = (size_t)y * width + tx0;
    float16 z = vload16(j, zbuf);
    if (lp.resolve == ST_RESOLVE_OPAQUE) {
      for (int i = 0; i < ST_TILE && tx0 + i < width; ++i)
        image[row + i] = (float4)(((float*)&c.r)[i], ((float*)&c.g)[i], ((float*)&c.b)[i], ((float*)&c.a)[i]);
    } else {
      /* under: acc += T·(c·α, α), T ·= 1 − α — the same operations, in the same order, as
       * compositing the sorted fragment buffer (composite.cl), so the results are bit-identical */
      for (int i = 0; i < ST_TILE && tx0 + i < width; ++i) {
        uint pr = ((uint*)&prim)[i];
        if (pr == ST_NONE) continue;
        float a = ((float*)&c.a)[i];
        float4 col = (float4)(((float*)&c.r)[i] * a, ((float*)&c.g)[i] * a, ((float*)&c.b)[i] * a, a);
        float T = transmittance[row + i];
        image[row + i] += T * col;
        T *= 1.0f - a;
        transmittance[row + i] = T;
        layer_z[row + i] = ((float*)&z)[i];
        layer_prim[row + i] = pr;
        ++won;
        max_t = fmax(max_t, T);
      }
    }
    if (lp.write_keys) {
      for (int i = 0; i < ST_TILE && tx0 + i < width; ++i) {
        uint pr = ((uint*)&prim)[i];
        nearest_key[row + i] = pr == ST_NONE ? ~0UL : depth_key(((float*)&z)[i], pr);
      }
    }
  }
  __global uint* ts = tile_stats + ST_TILE_STATS * tile;
  write_coverage_stats(cnt, ts);
  ts[ST_TS_WON] = won;
  ts[ST_TS_MAX_T] = as_uint(max_t);
}

__kernel void raster_count(__global const StSetupTri* tris, __global const uint* bins,
                           __global const uint* tile_start, uint tiles_x, int width, int height,
                           __global uint* pixel_count, __global uint* tile_count,
                           __global uint* tile_stats) {
  uint tile = get_global_id(0);
  int tx0 = (int)(tile % tiles_x) * ST_TILE, ty0 = (int)(tile / tiles_x) * ST_TILE;
  int16 cnt[ST_TILE];
  for (int j = 0; j < ST_TILE; ++j) cnt[j] = (int16)0;
  for (uint b = tile_start[tile]; b < tile_start[tile + 1]; ++b) {
    __global const StSetupTri* t = tris + bins[b];
    TileCover c;
    if (!tile_cover(t, tx0, ty0, &c)) continue;
    for (int j = c.j0; j <= c.j1; ++j) cnt[j] -= cover_row(&c); /* mask lanes are −1 */
  }
  for (int j = 0; j < ST_TILE && ty0 + j < height; ++j)
    for (int i = 0; i < ST_TILE && tx0 + i < width; ++i)
      pixel_count[(size_t)(ty0 + j) * width + tx0 + i] = (uint)((int*)&cnt[j])[i];
  write_coverage_stats(cnt, tile_stats + ST_TILE_STATS * tile);
  tile_count[tile] = tile_stats[ST_TILE_STATS * tile + ST_TS_FRAGMENTS];
}

__kernel void raster_fill(__global const StSetupTri* tris, __global const uint* bins,
                          __global const uint* tile_start, uint tiles_x, int width, int height,
                          SHADE_INPUT_ARGS, __global const uint* pixel_count,
                          __global const uint* tile_frag_start, uint tile_first, uint frag_base,
                          __global uint* pixel_offset, __global ulong* frag_key, __global float4* frag_color) {
  /* a batch of tiles [tile_first, ...) whose fragments start at frag_base (memory budget) */
  uint tile = tile_first + get_global_id(0);
  int tx0 = (int)(tile % tiles_x) * ST_TILE, ty0 = (int)(tile / tiles_x) * ST_TILE;
  uint cursor[ST_TILE * ST_TILE];
  uint acc = tile_frag_start[tile] - frag_base;
  for (int j = 0; j < ST_TILE; ++j) {
    for (int i = 0; i < ST_TILE; ++i) {
      int x = tx0 + i, y = ty0 + j;
      cursor[j * ST_TILE + i] = acc;
      if (x < width && y < height) {
        size_t p = (size_t)y * width + x;
        pixel_offset[p] = acc;
        acc += pixel_count[p];
      }
    }
  }
  ShadeInputs in = SHADE_INPUTS_INIT;
  float16 px = convert_float16((int16)tx0 + LANES16) + 0.5f;
  for (uint b = tile_start[tile]; b < tile_start[tile + 1]; ++b) {
    __global const StSetupTri* t = tris + bins[b];
    TileCover c;
    if (!tile_cover(t, tx0, ty0, &c)) continue;
    float16 zcol = depth_columns(t, tx0);
    for (int j = c.j0; j <= c.j1; ++j) {
      int16 m = cover_row(&c);
      if (!any(m)) continue;
      float16 z = depth_row(t, zcol, ty0 + j);
      Rgba16 c = shade_row(t, px, (float)(ty0 + j) + 0.5f, &in);
      c.r *= c.a; /* premultiplied */
      c.g *= c.a;
      c.b *= c.a;
      for (int i = 0; i < ST_TILE; ++i) {
        if (((int*)&m)[i] == 0) continue;
        uint slot = cursor[j * ST_TILE + i]++;
        frag_key[slot] = depth_key(((float*)&z)[i], t->prim);
        frag_color[slot] = (float4)(((float*)&c.r)[i], ((float*)&c.g)[i], ((float*)&c.b)[i], ((float*)&c.a)[i]);
      }
    }
  }
}
