/* strata — per-pixel fragment lists, one work-item per 16×16 tile (host/fragment_lists.cpp):
 *
 * raster_count:     fragments per pixel and per tile (the count pass).
 * raster_fill:      every fragment's key and shaded colour, per pixel in key-id order, at
 *                   offsets from the scanned counts: storage is exactly the scene's fragments
 *                   (read back by Renderer::fragments).
 * raster_composite: each tile's fragments filled into a reused scratch and composited per
 *                   pixel at once, in the key's order (abuffer's crowded tiles), a draw order
 *                   (the painter's methods) or the BSP pieces' order (bsp). */
#include "blend.cl"
#include "methods/bsp.cl"
#include "tile.cl"

/* With `only_flagged`, only the tiles raster_exact left to the fragment lists (ST_TS_WON = 1)
 * are counted; the others get a tile count of 0 and keep their statistics. (sample_x, sample_y):
 * the coverage of the sample that far off the centres, in sixteenths of a pixel (one sample of a
 * multisample frame, Renderer::fragments), else 0, 0. */
__kernel void raster_count(__global const StSetupTri* tris, __global const uint* bins,
                           __global const uint* tile_start, uint tiles_x, int width, int height,
                           __global uint* pixel_count, __global uint* tile_count,
                           __global uint* tile_stats, uint only_flagged, int sample_x, int sample_y) {
  uint tile = get_global_id(0);
  if (only_flagged && tile_stats[ST_TILE_STATS * tile + ST_TS_WON] == 0) {
    tile_count[tile] = 0;
    return;
  }
  int tx0 = (int)(tile % tiles_x) * ST_TILE, ty0 = (int)(tile / tiles_x) * ST_TILE;
  int16 cnt[ST_TILE];
  for (int j = 0; j < ST_TILE; ++j) cnt[j] = (int16)0;
  const uint b_end = tile_start[tile + 1];
  const int centres = (sample_x | sample_y) == 0;
  for (uint b = tile_start[tile]; b < b_end; ++b) {
    prefetch_record_ahead(tris, bins, b, b_end);
    __global const StSetupTri* t = tris + bins[b];
    SmallRecord sr;
    if (centres && small_record(t, tx0, ty0, &sr)) {
      for (uint bits = sr.covered; bits; bits &= bits - 1) {
        const int k = __builtin_ctz(bits);
        ((int*)&cnt[sr.j0 + k / 2])[sr.i0 + k % 2] += 1;
      }
      continue;
    }
    TileCover c;
    if (!tile_cover_at(t, tx0, ty0, &c, 0, sample_x, sample_y)) continue;
    for (int j = c.j0; j <= c.j1; ++j) cnt[j] -= cover_row(&c); /* mask lanes are −1 */
  }
  for (int j = 0; j < ST_TILE && ty0 + j < height; ++j)
    for (int i = 0; i < ST_TILE && tx0 + i < width; ++i)
      pixel_count[(size_t)(ty0 + j) * width + tx0 + i] = (uint)((int*)&cnt[j])[i];
  write_coverage_stats(cnt, tile_stats + ST_TILE_STATS * tile);
  tile_count[tile] = tile_stats[ST_TILE_STATS * tile + ST_TS_FRAGMENTS];
}

/* One fragment at pixel p's cursor: its key and premultiplied colour col (in the tint variant
 * followed by its transmittance through `filter`); returns its slot. */
inline uint put_fragment_colour(uint* cursor, int p, float z, uint key_id, float4 col, float3 filter,
                                __global ulong* frag_key, __global float4* frag_color) {
  const uint slot = cursor[p]++;
  frag_key[slot] = depth_key(z, key_id);
#if ST_TINT
  frag_color[2 * (size_t)slot] = col;
  frag_color[2 * (size_t)slot + 1] = tint_transmittance(col.w, filter);
#else
  frag_color[slot] = col;
#endif
  return slot;
}

/* Lane i of row colours c as one fragment at pixel p's cursor (put_fragment_colour). */
inline uint put_fragment(uint* cursor, int p, float z, uint key_id, const Rgba16* c, int i, float3 filter,
                         __global ulong* frag_key, __global float4* frag_color) {
  const float4 col = (float4)(((const float*)&c->r)[i], ((const float*)&c->g)[i], ((const float*)&c->b)[i],
                              ((const float*)&c->a)[i]);
  return put_fragment_colour(cursor, p, z, key_id, col, filter, frag_key, frag_color);
}

/* A small record's covered fragments (small_record) at their pixels' cursors: fill_tile's keys
 * and colours (a shaded material shaded by premultiplied_row with the row's covered lanes: their
 * bits, as the row path's packing would give). */
__attribute__((noinline)) void small_fragments(__global const StSetupTri* t, const SmallRecord* sr, int tx0, int ty0,
                                               const ShadeInputs* in, uint* cursor, __global ulong* frag_key,
                                               __global float4* frag_color) {
  FlatColour fc = flat_colour(t, in);
  const float3 filter = tint_filter(t, in);
  if (fc.flat) { /* one colour: no rows of lanes */
    for (uint bits = sr->covered; bits; bits &= bits - 1) {
      const int k = __builtin_ctz(bits);
      put_fragment_colour(cursor, (sr->j0 + k / 2) * ST_TILE + sr->i0 + k % 2, sr->z[k], key_id_of(t), fc.c, filter,
                          frag_key, frag_color);
    }
    return;
  }
  const float16 px = convert_float16((int16)tx0 + LANES16) + 0.5f;
  for (int dj = 0; dj < sr->h; ++dj) {
    const uint row = small_row_bits(sr, dj);
    if (!row) continue;
    const int j = sr->j0 + dj;
    Rgba16 c = {(float16)fc.c.x, (float16)fc.c.y, (float16)fc.c.z, (float16)fc.c.w};
    if (!fc.flat) c = premultiplied_row(t, &fc, small_row_mask(sr, row), px, (float)(ty0 + j) + 0.5f, in);
    for (uint bits = row; bits; bits &= bits - 1) {
      const int di = __builtin_ctz(bits), i = sr->i0 + di;
      put_fragment(cursor, j * ST_TILE + i, sr->z[dj * 2 + di], key_id_of(t), &c, i, filter, frag_key, frag_color);
    }
  }
}

/* Writes the tile's fragments: each pixel's from cursor[pixel] on, in key-id order — key,
 * premultiplied colour (in the tint variant followed by its transmittance) and, with a BSP tree
 * (bsp not 0), the piece that holds it. (sx, sy): a sample's coverage and depth (raster_count's),
 * the colour shaded at the centre. */
inline void fill_tile(__global const StSetupTri* tris, __global const uint* bins, __global const uint* tile_start,
                      uint tile, int tx0, int ty0, const ShadeInputs* in, uint* cursor, __global ulong* frag_key,
                      __global float4* frag_color, const BspTree* bsp, __global uint* frag_piece, int sx, int sy) {
  float16 px = convert_float16((int16)tx0 + LANES16) + 0.5f;
  BinWalk bw = bin_walk_sample(tris, bins, tile_start, tile, tx0, ty0, sx, sy);
  const float dy = (float)sy / 16.0f;
  const int smalls = (sx | sy) == 0 && !bsp; /* small_record: the centres, no BSP pieces */
  for (;;) {
    /* next_covering, with a small record's fragments written at once */
    SmallRecord sr;
    while (smalls && next_small(&bw, &sr))
      if (sr.covered) small_fragments(bw.t, &sr, tx0, ty0, in, cursor, frag_key, frag_color);
    if (!next_covering(&bw)) break;
    __global const StSetupTri* t = bw.t;
    FlatColour fc = flat_colour(t, in);
    PackedShade ps;
    int packed = packable(&fc) && pack_and_shade(t, &bw.c, tx0, ty0, in, &ps);
    float3 filter = tint_filter(t, in);
    for (int j = bw.c.j0; j <= bw.c.j1; ++j) {
      int16 m = cover_row(&bw.c);
      if (!any_lane(m)) continue;
      float16 z = depth_row_at(t, bw.zcol, ty0 + j, dy);
      Rgba16 c = packed ? unpack_row(&ps, j) : premultiplied_row(t, &fc, m, px, (float)(ty0 + j) + 0.5f, in);
      uint16 piece = (uint16)0;
      if (bsp) {
        uint root = bsp->root[t->prim];
        piece = (root & ST_BSP_DECISION) ? bsp_row_pieces(root, m, z, bsp, tris, t, tx0, ty0 + j) : (uint16)root;
      }
      for (uint bits = lane_bits16(m); bits; bits &= bits - 1) {
        const int i = __builtin_ctz(bits);
        uint slot =
            put_fragment(cursor, j * ST_TILE + i, ((float*)&z)[i], key_id_of(t), &c, i, filter, frag_key, frag_color);
        if (bsp) frag_piece[slot] = ((uint*)&piece)[i];
      }
    }
  }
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
                          __global ulong* frag_key, __global float4* frag_color, int sample_x, int sample_y) {
  uint tile = get_global_id(0);
  int tx0 = (int)(tile % tiles_x) * ST_TILE, ty0 = (int)(tile / tiles_x) * ST_TILE;
  uint cursor[ST_TILE * ST_TILE];
  tile_cursors(pixel_count, tx0, ty0, width, height, tile_frag_start[tile], cursor);
  for (int j = 0; j < ST_TILE && ty0 + j < height; ++j)
    for (int i = 0; i < ST_TILE && tx0 + i < width; ++i)
      pixel_offset[(size_t)(ty0 + j) * width + tx0 + i] = cursor[j * ST_TILE + i];
  ShadeInputs in = SHADE_INPUTS_INIT;
  fill_tile(tris, bins, tile_start, tile, tx0, ty0, &in, cursor, frag_key, frag_color, 0, 0, sample_x, sample_y);
}

/* The fragment-buffer methods (abuffer, sorted, convex, bsp) in one pass over the tiles: each of
 * `slots` work-items takes the tiles slot, slot + slots, … and composites each while its
 * fragments are in cache: the tile's fragments are filled into the slot's scratch (`capacity`
 * fragments: the largest tile's) and each pixel sorted (by the key, a draw order or the BSP
 * pieces' order) and composited.
 * Device memory is slots × capacity fragments, not the frame's. With `only_flagged`, only the
 * tiles raster_exact left to the lists (tile_stats: ST_TS_WON = 1). With sample_count > 1 (the
 * crowded tiles of raster_exact_ms), the fragments are sample sample_index's (sample_x, sample_y:
 * raster_count's) and the image sums the samples in order, the last one added and times
 * 1 / sample_count: raster_exact_ms's operations. */
__kernel void raster_composite(__global const StSetupTri* tris, __global const uint* bins,
                               __global const uint* tile_start, uint tiles_x, int width, int height,
                               SHADE_INPUT_ARGS, __global const uint* pixel_count, uint tiles, uint slots,
                               uint capacity, __global ulong* frag_key, __global float4* frag_color,
                               __global uint* frag_piece, uint mode, __global const ulong* table,
                               __global const uint* key_flags, __global const uint* bsp_root,
                               __global const StBspDecision* bsp_decisions, __global const uint* bsp_candidates,
                               __global const uchar* bsp_eye_front, __global const uint* key_ids,
                               __global const uint* setup_offsets, float4 background, __global float4* image,
                               uint only_flagged, int sample_x, int sample_y, uint sample_index, uint sample_count,
                               __global const uint* tile_stats) {
  uint slot = get_global_id(0);
  size_t base = (size_t)slot * capacity;
  __global ulong* k = frag_key + base;
  __global float4* c = frag_color + ST_FRAG_VECS * base;
  __global uint* pc = frag_piece + (mode == ST_ORDER_PIECE ? base : 0);
  ShadeInputs in = SHADE_INPUTS_INIT;
  const BspTree tree = {bsp_root, bsp_decisions, bsp_candidates, bsp_eye_front, key_ids, setup_offsets, planes};
  const BspTree* bsp = mode == ST_ORDER_PIECE ? &tree : 0;
  for (uint tile = slot; tile < tiles; tile += slots) {
    if (only_flagged && tile_stats[ST_TILE_STATS * tile + ST_TS_WON] == 0) continue;
    int tx0 = (int)(tile % tiles_x) * ST_TILE, ty0 = (int)(tile / tiles_x) * ST_TILE;
    uint cursor[ST_TILE * ST_TILE];
    tile_cursors(pixel_count, tx0, ty0, width, height, 0, cursor);
    fill_tile(tris, bins, tile_start, tile, tx0, ty0, &in, cursor, k, c, bsp, pc, sample_x, sample_y);
    uint start = 0;
    for (int j = 0; j < ST_TILE && ty0 + j < height; ++j)
      for (int i = 0; i < ST_TILE && tx0 + i < width; ++i) {
        size_t p = (size_t)(ty0 + j) * width + tx0 + i;
        uint n = pixel_count[p];
        float4 px = composite_pixel(k + start, c + ST_FRAG_VECS * start, pc + (mode == ST_ORDER_PIECE ? start : 0), n,
                                    mode, table, key_flags, background);
        if (sample_count > 1 && sample_index > 0) px = image[p] + px;
        if (sample_count > 1 && sample_index + 1 == sample_count) px = px * (1.0f / (float)sample_count);
        image[p] = px;
        start += n;
      }
  }
}
