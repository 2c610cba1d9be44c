/* strata — per-tile rasterization. One work-item owns one 16×16 tile: it walks the tile's bin
 * (key-id order, see setup.cl) and evaluates each row of 16 pixels as one int16/float16 vector, with
 * select instead of branches, so PoCL emits wide SIMD code (docs/rasterization.md §4).
 *
 * raster_layer:   the nearest competing fragment per pixel, shaded: the opaque method, one pass of
 *                 depth peeling, screen-door stipple.
 * raster_count:   fragments per pixel and per tile (the count pass of the fragment buffer).
 * raster_fill:    every fragment's key and shaded colour, per pixel in key-id order, at
 *                 offsets from the scanned counts: storage is exactly the scene's fragments.
 * raster_exact:   the exact method (abuffer) with no fragment storage: each tile's triangles
 *                 sorted, composited row by row in registers, checked per pixel.
 * raster_composite: the fill per tile into a reused scratch, composited at once (the painter's
 *                 methods, and abuffer's tiles of more triangles than raster_exact sorts). */
#include "blend.cl"
#include "tile.cl"

/* Screen-door thresholds: a fragment survives where its alpha exceeds the pattern's value.
 * Ordered patterns have n² cells, thresholds (rank + ½)/n², so n² + 1 levels of coverage. */
inline float16 stipple_row(uint pattern, int tx0, int y, uint key_id) {
  if (pattern == ST_STIPPLE_RANDOM) {
    /* an integer hash of (x, y, key id): surfaces of equal alpha get independent masks, and a
     * triangle gets the same mask wherever it sits in the scene's list */
    uint16 h = convert_uint16((int16)tx0 + LANES16) * 0x9E3779B1u ^ (uint16)((uint)y * 0x85EBCA77u) ^
               (uint16)(key_id * 0xC2B2AE3Du);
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

/* One layer per pixel: the nearest fragment among those that compete (all of them, or only
 * those behind the previous layer when peeling, or only those a stipple pattern lets through),
 * then the winner is shaded and either written opaque or under-composited (depth peeling). */
__kernel void raster_layer(__global const StSetupTri* tris, __global const uint* bins,
                           __global const uint* tile_start, uint tiles_x, int width, int height,
                           SHADE_INPUT_ARGS, StLayerParams lp, __global float4* image,
                           __global float* transmittance, __global float* layer_z, __global uint* layer_id,
                           __global ulong* nearest_key, __global const uchar* stencil,
                           __global uint* tile_stats) {
  uint tile = get_global_id(0);
  int tx0 = (int)(tile % tiles_x) * ST_TILE, ty0 = (int)(tile / tiles_x) * ST_TILE;
  float zbuf[ST_TILE * ST_TILE];
  uint ibuf[ST_TILE * ST_TILE];
  float pz[ST_TILE * ST_TILE]; /* the previous layer, when peeling */
  uint pp[ST_TILE * ST_TILE]; /* its key ids */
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
        pp[j * ST_TILE + i] = in_image ? layer_id[p] : ST_NONE;
      }
    }
  }
  int16 stencil_row[ST_TILE]; /* a mirror's mask: only these pixels take fragments */
  for (int j = 0; j < ST_TILE; ++j) {
    stencil_row[j] = (int16)-1;
    if (lp.use_stencil)
      for (int i = 0; i < ST_TILE; ++i) {
        int x = tx0 + i, y = ty0 + j;
        ((int*)&stencil_row[j])[i] = (x < width && y < height && stencil[(size_t)y * width + x]) ? -1 : 0;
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
    uint key_id = key_id_of(t);
    for (int j = c.j0; j <= c.j1; ++j) {
      int16 m = cover_row(&c);
      if (!any_lane(m)) continue;
      cnt[j] -= m; /* mask lanes are −1 */
      m &= stencil_row[j];
      float16 z = depth_row(t, zcol, ty0 + j);
      if (lp.peel != ST_PEEL_NONE) {
        float16 prev_z = vload16(j, pz);
        int16 behind = isgreater(z, prev_z);
        if (lp.peel == ST_PEEL_KEY) behind |= isequal(z, prev_z) & ((uint16)key_id > vload16(j, pp));
        m &= behind;
      }
      if (lp.stipple != ST_STIPPLE_NONE) m &= isless(stipple_row(lp.stipple, tx0, ty0 + j, key_id), alpha);
      float16 zb = vload16(j, zbuf);
      /* strict less in arrival (key-id) order is the key order: a later triangle at equal depth
       * has the larger key id */
      int16 win = m & isless(z, zb);
      vstore16(select(zb, z, win), j, zbuf);
      vstore16(select(vload16(j, ibuf), (uint16)ti, win), j, ibuf);
    }
  }
  /* deferred shading, one row at a time */
  ShadeInputs in = SHADE_INPUTS_INIT;
  float16 px = convert_float16((int16)tx0 + LANES16) + 0.5f;
  uint won = 0;
  float max_t = 0.0f;
  for (int j = 0; j < ST_TILE && ty0 + j < height; ++j) {
    int y = ty0 + j;
    uint16 ids = vload16(j, ibuf), key;
    Rgba16 bg = {(float16)lp.bg_r, (float16)lp.bg_g, (float16)lp.bg_b, (float16)lp.bg_a};
    Rgba16 c = shade_winners(tris, ids, px, (float)y + 0.5f, &in, bg, &key);
    if (lp.resolve == ST_RESOLVE_OPAQUE) c.a = select(c.a, (float16)1.0f, ids != (uint16)ST_NONE); /* alpha ignored */
    size_t row = (size_t)y * width + tx0;
    float16 z = vload16(j, zbuf);
    if (lp.resolve == ST_RESOLVE_OPAQUE) {
      for (int i = 0; i < ST_TILE && tx0 + i < width; ++i)
        image[row + i] = (float4)(((float*)&c.r)[i], ((float*)&c.g)[i], ((float*)&c.b)[i], ((float*)&c.a)[i]);
    } else {
      /* under: acc += T·(c·α, α), T ·= 1 − α — the same operations, in the same order, as
       * compositing the sorted fragment buffer (composite.cl), so the results are bit-identical */
      for (int i = 0; i < ST_TILE && tx0 + i < width; ++i) {
        uint kid = ((uint*)&key)[i];
        if (kid == ST_NONE) continue;
        float a = ((float*)&c.a)[i];
        float4 col = (float4)(((float*)&c.r)[i] * a, ((float*)&c.g)[i] * a, ((float*)&c.b)[i] * a, a);
        float T = transmittance[row + i];
        image[row + i] += T * col;
        T *= 1.0f - a;
        transmittance[row + i] = T;
        layer_z[row + i] = ((float*)&z)[i];
        layer_id[row + i] = kid;
        ++won;
        max_t = fmax(max_t, T);
      }
    }
    if (lp.write_keys) {
      for (int i = 0; i < ST_TILE && tx0 + i < width; ++i) {
        uint kid = ((uint*)&key)[i];
        nearest_key[row + i] = kid == ST_NONE ? ~0UL : depth_key(((float*)&z)[i], kid);
      }
    }
  }
  __global uint* ts = tile_stats + ST_TILE_STATS * tile;
  write_coverage_stats(cnt, ts);
  ts[ST_TS_WON] = won;
  ts[ST_TS_MAX_T] = as_uint(max_t);
}

/* With `only_flagged`, only the tiles raster_exact left to the fragment lists (ST_TS_WON = 1)
 * are counted; the others get a tile count of 0 and keep their statistics. */
__kernel void raster_count(__global const StSetupTri* tris, __global const uint* bins,
                           __global const uint* tile_start, uint tiles_x, int width, int height,
                           __global uint* pixel_count, __global uint* tile_count,
                           __global uint* tile_stats, uint only_flagged) {
  uint tile = get_global_id(0);
  if (only_flagged && tile_stats[ST_TILE_STATS * tile + ST_TS_WON] == 0) {
    tile_count[tile] = 0;
    return;
  }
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

/* The lanes of tile row y (pixels tx0 + lane) that setup record r covers: its bounding box and
 * edge functions there, the same integers tile_cover and cover_row evaluate. */
inline int16 cover_lanes(__global const StSetupTri* r, int tx0, int y) {
  if (y < r->bbox[1] || y > r->bbox[3]) return (int16)0;
  int16 x = (int16)tx0 + LANES16;
  int16 m = (x >= (int16)r->bbox[0]) & (x <= (int16)r->bbox[2]);
  for (int e = 0; e < 3 && any_lane(m); ++e) {
    long A = r->A[e];
    long k = r->K[e] + A * tx0 + (long)r->B[e] * y;
    if (k + max(A, 0L) * (ST_TILE - 1) < 0) return (int16)0;
    if (k + min(A, 0L) * (ST_TILE - 1) >= 0) continue;
    m &= ((int16)(int)k + (int)A * LANES16) >= 0; /* within 15·|A| of zero: fits */
  }
  return m;
}

/* The BSP pieces of one tile row's fragments (lanes `lanes`, depths z) of setup record t, from
 * its source's root target (ST_BSP_DECISION | its first decision; host/bsp_tree.hpp). At each
 * decision the source's part straddles a node's plane: a fragment goes to the near side (the
 * eye's, the side the order table puts in front) iff its key is below the key at its pixel of a
 * triangle C kept at the node, C's depth computed from C's setup record by depth_columns and
 * depth_row, as for C's own fragment there. C is the first candidate with a setup record
 * covering the pixel (the record that rasterized C there; a clipped triangle has several), else
 * the first candidate with a record at all (by extrapolation: no coplanar fragment is at this
 * pixel, and all fragments decided at this node compare with the same key). So wherever C has a
 * fragment too, the two are in the key's order, bit for bit, and fragments decided at one node
 * are in the key's order across it. Where no candidate has a setup record in this view (culled,
 * off-screen, degenerate), none has fragments: the fragment goes by the sign of the plane's
 * distance at its barycentrics instead.
 * The row's lanes walk together: each decision is evaluated once for all lanes at it, and lanes
 * that part go on as separate groups (at most 16, so the stack holds 15). */
inline uint16 bsp_row_pieces(uint root, int16 lanes, float16 z, __global const StBspDecision* decisions,
                             __global const uint* candidates, __global const uchar* eye_front,
                             __global const StSetupTri* tris, __global const uint* key_ids,
                             __global const uint* setup_offsets, __global const StSetupTri* t, int tx0, int y) {
  uint16 piece = (uint16)0;
  uint stack_target[ST_TILE];
  int16 stack_lanes[ST_TILE];
  int top = 0;
  uint target = root;
  int16 m = lanes;
  uint16 kid = (uint16)key_id_of(t);
  for (;;) {
    while (target & ST_BSP_DECISION) {
      __global const StBspDecision* d = decisions + (target & ~ST_BSP_DECISION);
      /* per lane: the reference depth and id, and whether one is set */
      float16 rz = (float16)0.0f;
      uint16 rp = (uint16)0;
      int16 have = ~m; /* lanes not walking here need none */
      __global const StSetupTri* any = 0;
      uint any_key = 0;
      for (uint c = d->first_candidate; c < d->first_candidate + d->candidate_count && !all_lanes(have); ++c) {
        /* the candidate's setup records: at its key id (setup emits in key-id order) */
        uint ck = key_ids[candidates[c]], first = setup_offsets[ck], n = setup_offsets[ck + 1] - first;
        if (n == 0) continue;
        if (!any) {
          any = tris + first;
          any_key = ck;
          if (d->candidate_count == 1 && n == 1) break; /* the only record: no need to look */
        }
        for (uint r = first; r < first + n && !all_lanes(have); ++r) {
          int16 cov = cover_lanes(tris + r, tx0, y) & ~have;
          if (!any_lane(cov)) continue;
          rz = select(rz, depth_row(tris + r, depth_columns(tris + r, tx0), y), cov);
          rp = select(rp, (uint16)ck, cov);
          have |= cov;
        }
      }
      int16 front;
      if (!any) {
        float16 px = convert_float16((int16)tx0 + LANES16) + 0.5f, u, v;
        source_uv_row16(t, px, (float)y + 0.5f, &u, &v);
        front = isgreater((d->d0 + d->du * u) + d->dv * v, 0.0f);
      } else {
        int16 rest = ~have;
        if (any_lane(rest)) {
          rz = select(rz, depth_row(any, depth_columns(any, tx0), y), rest);
          rp = select(rp, (uint16)any_key, rest);
        }
        int16 near = isless(z, rz) | (isequal(z, rz) & (kid < rp));
        front = eye_front[d->node] ? near : ~near;
      }
      int16 f = m & front, b = m & ~front;
      if (any_lane(f) && any_lane(b)) {
        stack_target[top] = d->back;
        stack_lanes[top++] = b;
        target = d->front;
        m = f;
      } else {
        target = any_lane(f) ? d->front : d->back;
      }
    }
    piece = select(piece, (uint16)target, m);
    if (top == 0) break;
    target = stack_target[--top];
    m = stack_lanes[top];
  }
  return piece;
}

/* Writes the tile's fragments: each pixel's from cursor[pixel] on, in key-id order — key,
 * premultiplied colour and, with `bsp`, the BSP piece that holds it. */
inline void fill_tile(__global const StSetupTri* tris, __global const uint* bins, __global const uint* tile_start,
                      uint tile, int tx0, int ty0, const ShadeInputs* in, uint* cursor, __global ulong* frag_key,
                      __global float4* frag_color, uint bsp, __global const uint* bsp_root,
                      __global const StBspDecision* bsp_decisions, __global const uint* bsp_candidates,
                      __global const uchar* bsp_eye_front, __global const uint* key_ids,
                      __global const uint* setup_offsets, __global uint* frag_piece) {
  float16 px = convert_float16((int16)tx0 + LANES16) + 0.5f;
  FOR_EACH_COVERED_ROW({
    Rgba16 c = shade_row16(t, px, (float)(ty0 + j) + 0.5f, in);
    c.r *= c.a; /* premultiplied */
    c.g *= c.a;
    c.b *= c.a;
    uint16 piece = (uint16)0;
    if (bsp) {
      uint root = bsp_root[t->prim];
      piece = (root & ST_BSP_DECISION) ? bsp_row_pieces(root, m, z, bsp_decisions, bsp_candidates, bsp_eye_front, tris,
                                                        key_ids, setup_offsets, t, tx0, ty0 + j)
                                       : (uint16)root;
    }
    for (int i = 0; i < ST_TILE; ++i) {
      if (((int*)&m)[i] == 0) continue;
      uint slot = cursor[j * ST_TILE + i]++;
      frag_key[slot] = depth_key(((float*)&z)[i], key_id_of(t));
      frag_color[slot] = (float4)(((float*)&c.r)[i], ((float*)&c.g)[i], ((float*)&c.b)[i], ((float*)&c.a)[i]);
      if (bsp) frag_piece[slot] = ((uint*)&piece)[i];
    }
  })
}

/* Per-pixel starts of the tile's fragments from `base` on, in row-major pixel order. */
inline void tile_cursors(__global const uint* pixel_count, int tx0, int ty0, int width, int height, uint base,
                         uint* cursor) {
  for (int j = 0; j < ST_TILE; ++j)
    for (int i = 0; i < ST_TILE; ++i) {
      int x = tx0 + i, y = ty0 + j;
      cursor[j * ST_TILE + i] = base;
      if (x < width && y < height) base += pixel_count[(size_t)y * width + x];
    }
}

/* The fragment buffer for reading back: every tile's fragments at their scanned offsets. */
__kernel void raster_fill(__global const StSetupTri* tris, __global const uint* bins,
                          __global const uint* tile_start, uint tiles_x, int width, int height,
                          SHADE_INPUT_ARGS, __global const uint* pixel_count,
                          __global const uint* tile_frag_start, __global uint* pixel_offset,
                          __global ulong* frag_key, __global float4* frag_color) {
  uint tile = get_global_id(0);
  int tx0 = (int)(tile % tiles_x) * ST_TILE, ty0 = (int)(tile / tiles_x) * ST_TILE;
  uint cursor[ST_TILE * ST_TILE];
  tile_cursors(pixel_count, tx0, ty0, width, height, tile_frag_start[tile], cursor);
  for (int j = 0; j < ST_TILE && ty0 + j < height; ++j)
    for (int i = 0; i < ST_TILE && tx0 + i < width; ++i)
      pixel_offset[(size_t)(ty0 + j) * width + tx0 + i] = cursor[j * ST_TILE + i];
  ShadeInputs in = SHADE_INPUTS_INIT;
  fill_tile(tris, bins, tile_start, tile, tx0, ty0, &in, cursor, frag_key, frag_color, 0, 0, 0, 0, 0, 0, 0, 0);
}

/* The exact method, one work-item per tile, with no fragment storage: the tile's triangles
 * sorted by their depth planes at the centre of each one's bounding box within the tile (then
 * by id) and composited front to back in that order, one row at a time (rows outer, triangles
 * inner), so that the row's 16 lanes of (colour, transmittance), the last key and two fragments
 * held back stay in registers. That is each pixel's key order unless two of its triangles'
 * planes cross inside the tile, or their reference points rank them otherwise; holding two
 * fragments back puts one that arrives up to two places late in front of them. Each lane checks that every fragment's key (depth, id) comes
 * after the one composited before it; each lane that saw a fragment out of order is composited
 * again on its own, from its fragments gathered into private memory and sorted by the key.
 * Both paths use composite_pixel's operations in the key order, so they give its bits.
 * Writes the tile's coverage statistics and ST_TS_WON = 0; when the tile has more than
 * TILE_SORT_MAX triangles, nothing but zeros and ST_TS_WON = 1: the host then composites those
 * tiles from fragment lists (raster_count, raster_composite with only_flagged). */
#define TILE_SORT_MAX 256

/* The row width: a tile row is composited as 16 / ST_ROW_W segments of ST_ROW_W lanes, so that
 * the row's state (accumulator, transmittance, last key, two held-back fragments: 20 vectors)
 * fits the device's registers — 16 lanes on 512-bit vector units, 8 on 256-bit ones (the host
 * passes -DST_ROW_W from CL_DEVICE_NATIVE_VECTOR_WIDTH_FLOAT, or STRATA_VECTOR_WIDTH). Every
 * lane does the same operations at either width: the same bits. */
#ifndef ST_ROW_W
#define ST_ROW_W 16
#endif
#if ST_ROW_W == 8
#define XF float8
#define XI int8
#define XU uint8
#define X_(name) name##8
#define XLANES ((int8)(0, 1, 2, 3, 4, 5, 6, 7))
#define X_CONV_FLOAT convert_float8
inline int any_lane8(int8 m) {
  int4 b = m.lo | m.hi;
  int2 c = b.lo | b.hi;
  return (c.x | c.y) < 0;
}
#elif ST_ROW_W == 16
#define XF float16
#define XI int16
#define XU uint16
#define X_(name) name##16
#define XLANES LANES16
#define X_CONV_FLOAT convert_float16
#define any_lane16 any_lane
#else
#error "ST_ROW_W must be 8 or 16"
#endif
#define X_SEGMENTS (ST_TILE / ST_ROW_W)

/* Key order of the lanes: (z, id) before (lz, lid). */
inline XI key_before(XF z, XU id, XF lz, XU lid) {
  return isless(z, lz) | (isequal(z, lz) & (id < lid));
}

__kernel void raster_exact(__global const StSetupTri* tris, __global const uint* bins,
                           __global const uint* tile_start, uint tiles_x, int width, int height,
                           SHADE_INPUT_ARGS, float4 background, __global float4* image,
                           __global uint* tile_stats) {
  uint tile = get_global_id(0);
  int tx0 = (int)(tile % tiles_x) * ST_TILE, ty0 = (int)(tile / tiles_x) * ST_TILE;
  __global uint* ts = tile_stats + ST_TILE_STATS * tile;
  ShadeInputs sin_ = SHADE_INPUTS_INIT;
  const ShadeInputs* in = &sin_;
  /* each covering triangle, in bin (key-id) order a: per edge the value at the first covered
   * row's lane 0 and the steps (0, 0, 0 for an edge containing the tile), the rows and columns,
   * and for an unlit material its premultiplied colour (shade.cl: every pixel alike) */
  int ke[3][TILE_SORT_MAX], ka[3][TILE_SORT_MAX], kb[3][TILE_SORT_MAX];
  uint span[TILE_SORT_MAX]; /* j0 | j1 << 8 | x0 << 16 | x1 << 24 */
  uint tri_[TILE_SORT_MAX];
  float fr_[TILE_SORT_MAX], fg_[TILE_SORT_MAX], fb_[TILE_SORT_MAX], fa_[TILE_SORT_MAX];
  int flat_[TILE_SORT_MAX];
  /* the sort: depth at the tile's centre and the bin place, by insertion (equal depths stay in
   * bin order, which is id order) */
  float order_z[TILE_SORT_MAX];
  uint order_a[TILE_SORT_MAX];
  uint n = 0;
  for (uint b = tile_start[tile]; b < tile_start[tile + 1]; ++b) {
    uint ti = bins[b];
    __global const StSetupTri* t = tris + ti;
    TileCover cv;
    if (!tile_cover(t, tx0, ty0, &cv)) continue;
    if (n == TILE_SORT_MAX) {
      ts[ST_TS_FRAGMENTS] = ts[ST_TS_MAX_COUNT] = ts[ST_TS_COVERED] = ts[ST_TS_MAX_T] = 0; /* the count pass's */
      ts[ST_TS_WON] = 1;
      return;
    }
    uint a = n++;
    int x0 = max(t->bbox[0] - tx0, 0), x1 = min(t->bbox[2] - tx0, ST_TILE - 1);
    for (int e = 0; e < 3; ++e) {
      ke[e][a] = cv.erow[e];
      ka[e][a] = cv.ea[e].s1; /* lane i holds A·i */
      kb[e][a] = cv.eb[e];
    }
    span[a] = (uint)cv.j0 | (uint)cv.j1 << 8 | (uint)x0 << 16 | (uint)x1 << 24;
    tri_[a] = ti;
    StMaterial mt = in->materials[in->tri_material[t->prim]];
    uint mirror = in->tri_mirror[t->prim]; /* a reflecting mirror is shaded per lane */
    int flat = mt.model != ST_MODEL_PHONG && (mirror == ST_NONE || !(in->mirror_weight[mirror] > 0.0f));
    flat_[a] = flat;
    /* as shade_row's lanes, premultiplied as below */
    fr_[a] = mt.r * mt.a;
    fg_[a] = mt.g * mt.a;
    fb_[a] = mt.b * mt.a;
    fa_[a] = mt.a;
    /* the depth at the centre of the triangle's bounding box within the tile: the tile's centre
     * for a triangle over all of it, a point near a small one (its plane extrapolated to the
     * tile's centre may be far from any depth it has) */
    float rx = (float)tx0 + (float)(x0 + x1 + 1) * 0.5f, ry = (float)ty0 + (float)(cv.j0 + cv.j1 + 1) * 0.5f;
    float z = (t->z0 + t->zx * (rx - t->ox)) + t->zy * (ry - t->oy);
    uint k = a;
    for (; k > 0 && order_z[k - 1] > z; --k) {
      order_z[k] = order_z[k - 1];
      order_a[k] = order_a[k - 1];
    }
    order_z[k] = z;
    order_a[k] = a;
  }
/* Row j's coverage mask of triangle a in the segment of lanes xo … xo + ST_ROW_W − 1 (the values
 * cover_row reaches by adding the steps row by row), or `continue` when it covers nothing there. */
#define ROW_MASK_(a, m)                                                                  \
  uint sp_ = span[a];                                                                   \
  int j0_ = (int)(sp_ & 0xFF), j1_ = (int)((sp_ >> 8) & 0xFF);                          \
  if (j < j0_ || j > j1_) continue;                                                     \
  int d_ = j - j0_;                                                                     \
  XI m = (lanes >= (int)((sp_ >> 16) & 0xFF)) & (lanes <= (int)(sp_ >> 24)) &           \
         ((XI)(ke[0][a] + kb[0][a] * d_ + ka[0][a] * xo) + ka[0][a] * XLANES >= 0) &    \
         ((XI)(ke[1][a] + kb[1][a] * d_ + ka[1][a] * xo) + ka[1][a] * XLANES >= 0) &    \
         ((XI)(ke[2][a] + kb[2][a] * d_ + ka[2][a] * xo) + ka[2][a] * XLANES >= 0);
/* Triangle a's depths and premultiplied colour c = (r·α, g·α, b·α, α) on row j's segment:
 * depth_row's and depth_columns' operations for these lanes. */
#define ROW_FRAGMENT_(a)                                                                 \
  __global const StSetupTri* t = tris + tri_[a];                                        \
  XF z = (t->z0 + t->zx * (px - t->ox)) + t->zy * (py - t->oy);                         \
  z = select((XF)0.0f, fmin(z, 1.0f), isgreater(z, 0.0f));                             \
  XU kid = (XU)key_id_of(t);                                                            \
  XF r, g, bl, al;                                                                      \
  if (flat_[a]) {                                                                       \
    r = (XF)fr_[a];                                                                     \
    g = (XF)fg_[a];                                                                     \
    bl = (XF)fb_[a];                                                                    \
    al = (XF)fa_[a];                                                                    \
  } else {                                                                              \
    X_(Rgba) s_ = X_(shade_row)(t, px, py, in);                                         \
    r = s_.r * s_.a;                                                                    \
    g = s_.g * s_.a;                                                                    \
    bl = s_.b * s_.a;                                                                   \
    al = s_.a;                                                                          \
  }
  int16 cnt[ST_TILE];
  for (int seg = 0; seg < ST_TILE * X_SEGMENTS; ++seg) {
    const int j = seg / X_SEGMENTS, xo = (seg % X_SEGMENTS) * ST_ROW_W; /* row, first lane */
    const XI lanes = XLANES + xo;
    const XF px = X_CONV_FLOAT((XI)tx0 + lanes) + 0.5f;
    XF ar = (XF)0.0f, ag = (XF)0.0f, ab = (XF)0.0f, aa = (XF)0.0f, tr = (XF)1.0f;
    XF last_z = (XF)-3.0f; /* in front of the placeholders */
    XU last_id = (XU)0;
    /* two fragments held back, so that one up to two places out of order still goes in front of
     * them; they start as placeholders in front of every clamped depth and transparent (α = 0) */
    XF hz = (XF)-2.0f, hr = (XF)0.0f, hg = (XF)0.0f, hb = (XF)0.0f, ha = (XF)0.0f;
    XU hp = (XU)0;
    XF h2z = (XF)-1.0f, h2r = (XF)0.0f, h2g = (XF)0.0f, h2b = (XF)0.0f, h2a = (XF)0.0f;
    XU h2p = (XU)0;
    XI rbad = (XI)0, rcnt = (XI)0;
    float py = (float)(ty0 + j) + 0.5f;
    for (uint q = 0; q < n; ++q) {
      uint a = order_a[q];
      ROW_MASK_(a, m)
      if (!X_(any_lane)(m)) continue;
      rcnt -= m; /* mask lanes are −1 */
      ROW_FRAGMENT_(a)
      /* the new fragment F and the two held back H1, H2 (H1 before H2): the front one of the
       * three is composited and the other two held back. Lanes F does not cover keep H1, H2. */
      XI nm = ~m;
      XI f1 = nm | key_before(z, kid, hz, hp), f2 = nm | key_before(z, kid, h2z, h2p);
      /* emitted E = f1 ? F : H1; then H1 = f1 ? H1 : (f2 ? F : H2), H2 = f2 ? H2 : F */
      XF fz = select(hz, z, f1), fr = select(hr, r, f1), fg = select(hg, g, f1), fb = select(hb, bl, f1),
         fa = select(ha, al, f1);
      XU fp = select(hp, kid, f1);
#define SHIFT_(H1, H2, F)                      \
  H1 = select(select(H2, F, f2), H1, f1);      \
  H2 = select(F, H2, f2);
      SHIFT_(hz, h2z, z)
      SHIFT_(hp, h2p, kid)
      SHIFT_(hr, h2r, r)
      SHIFT_(hg, h2g, g)
      SHIFT_(hb, h2b, bl)
      SHIFT_(ha, h2a, al)
#undef SHIFT_
      /* acc += T·E; T ·= 1 − α, where F covers */
      XF T = tr;
      rbad |= m & ~key_before(last_z, last_id, fz, fp);
      ar = select(ar, ar + T * fr, m);
      ag = select(ag, ag + T * fg, m);
      ab = select(ab, ab + T * fb, m);
      aa = select(aa, aa + T * fa, m);
      tr = select(T, T * (1.0f - fa), m);
      last_z = select(last_z, fz, m);
      last_id = select(last_id, fp, m);
    }
    /* the two fragments still held back, front first (where they are the placeholders, adding
     * T·0 and multiplying by 1 − 0 leave every bit as it is) */
    rbad |= ~key_before(last_z, last_id, hz, hp);
    rbad |= ~key_before(hz, hp, h2z, h2p);
    ar = ar + tr * hr;
    ag = ag + tr * hg;
    ab = ab + tr * hb;
    aa = aa + tr * ha;
    tr = tr * (1.0f - ha);
    ar = ar + tr * h2r;
    ag = ag + tr * h2g;
    ab = ab + tr * h2b;
    aa = aa + tr * h2a;
    tr = tr * (1.0f - h2a);
    ((XI*)&cnt[j])[seg % X_SEGMENTS] = rcnt;
    if (X_(any_lane)(rbad)) {
      /* each lane seen out of order on its own: its fragments gathered in the sorted triangles'
       * order (so nearly in key order), sorted by the key by insertion and composited */
      float pz[TILE_SORT_MAX];
      uint pp[TILE_SORT_MAX];
      float4 pc[TILE_SORT_MAX];
      for (int i = 0; i < ST_ROW_W; ++i) {
        if (((int*)&rbad)[i] == 0) continue;
        uint np = 0;
        for (uint q = 0; q < n; ++q) {
          uint a = order_a[q];
          ROW_MASK_(a, m)
          if (((int*)&m)[i] == 0) continue;
          ROW_FRAGMENT_(a)
          float zi = ((float*)&z)[i];
          uint pi = key_id_of(t);
          uint k = np++;
          for (; k > 0 && (pz[k - 1] > zi || (pz[k - 1] == zi && pp[k - 1] > pi)); --k) {
            pz[k] = pz[k - 1];
            pp[k] = pp[k - 1];
            pc[k] = pc[k - 1];
          }
          pz[k] = zi;
          pp[k] = pi;
          pc[k] = (float4)(((float*)&r)[i], ((float*)&g)[i], ((float*)&bl)[i], ((float*)&al)[i]);
        }
        /* composite_pixel's operations */
        float4 acc = (float4)(0.0f);
        float T = 1.0f;
        for (uint k = 0; k < np; ++k) {
          acc += T * pc[k];
          T *= 1.0f - pc[k].w;
        }
        ((float*)&ar)[i] = acc.x;
        ((float*)&ag)[i] = acc.y;
        ((float*)&ab)[i] = acc.z;
        ((float*)&aa)[i] = acc.w;
        ((float*)&tr)[i] = T;
      }
    }
    if (ty0 + j < height) {
      XF T = tr;
      XF r = ar + T * background.x, g = ag + T * background.y, bl = ab + T * background.z, a = aa + T * background.w;
      size_t p = (size_t)(ty0 + j) * width + tx0 + xo;
      for (int i = 0; i < ST_ROW_W && tx0 + xo + i < width; ++i)
        image[p + i] = (float4)(((float*)&r)[i], ((float*)&g)[i], ((float*)&bl)[i], ((float*)&a)[i]);
    }
  }
#undef ROW_MASK_
#undef ROW_FRAGMENT_
  write_coverage_stats(cnt, ts);
  ts[ST_TS_WON] = 0;
  ts[ST_TS_MAX_T] = 0;
}

/* The fragment-buffer methods (abuffer, sorted, convex, bsp) in one pass over the tiles: each of
 * `slots` work-items takes the tiles slot, slot + slots, … and composites each while its
 * fragments are in cache: the tile's fragments are filled into the slot's scratch (`capacity`
 * fragments: the largest tile's) and each pixel sorted (by the key, a draw order or the BSP
 * pieces' order) and composited.
 * Device memory is slots × capacity fragments, not the frame's. With `only_flagged`, only the
 * tiles raster_exact left to the lists (tile_stats: ST_TS_WON = 1). */
__kernel void raster_composite(__global const StSetupTri* tris, __global const uint* bins,
                               __global const uint* tile_start, uint tiles_x, int width, int height,
                               SHADE_INPUT_ARGS, __global const uint* pixel_count, uint tiles, uint slots,
                               uint capacity, __global ulong* frag_key, __global float4* frag_color,
                               __global uint* frag_piece, uint mode, __global const ulong* table,
                               __global const uint* key_flags, __global const uint* bsp_root,
                               __global const StBspDecision* bsp_decisions, __global const uint* bsp_candidates,
                               __global const uchar* bsp_eye_front, __global const uint* key_ids,
                               __global const uint* setup_offsets, float4 background, __global float4* image,
                               uint only_flagged,
                               __global const uint* tile_stats) {
  uint slot = get_global_id(0);
  size_t base = (size_t)slot * capacity;
  __global ulong* k = frag_key + base;
  __global float4* c = frag_color + base;
  __global uint* pc = frag_piece + (mode == ST_ORDER_PIECE ? base : 0);
  ShadeInputs in = SHADE_INPUTS_INIT;
  for (uint tile = slot; tile < tiles; tile += slots) {
    if (only_flagged && tile_stats[ST_TILE_STATS * tile + ST_TS_WON] == 0) continue;
    int tx0 = (int)(tile % tiles_x) * ST_TILE, ty0 = (int)(tile / tiles_x) * ST_TILE;
    uint cursor[ST_TILE * ST_TILE];
    tile_cursors(pixel_count, tx0, ty0, width, height, 0, cursor);
    fill_tile(tris, bins, tile_start, tile, tx0, ty0, &in, cursor, k, c, mode == ST_ORDER_PIECE, bsp_root,
              bsp_decisions, bsp_candidates, bsp_eye_front, key_ids, setup_offsets, pc);
    uint start = 0;
    for (int j = 0; j < ST_TILE && ty0 + j < height; ++j)
      for (int i = 0; i < ST_TILE && tx0 + i < width; ++i) {
        size_t p = (size_t)(ty0 + j) * width + tx0 + i;
        uint n = pixel_count[p];
        image[p] = composite_pixel(k + start, c + start, pc + (mode == ST_ORDER_PIECE ? start : 0), n, mode, table,
                                   key_flags, background);
        start += n;
      }
  }
}
