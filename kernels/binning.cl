/* strata — binning of setup triangles into 16×16 screen tiles, in setup (key-id) order, without
 * atomics: the triangles are cut into contiguous chunks, one work-item per chunk, of about equal
 * work (the tiles their bounding boxes span, scanned: a few large triangles weigh as much as
 * thousands of small ones).
 *
 * bin_bounds: chunk c's triangles are those whose work prefix falls in [c·W/C, (c+1)·W/C);
 * bin_count:  counts[chunk][tile] = how many of the chunk's triangles touch the tile;
 * bin_offsets: per tile, turns the column counts[·][tile] into exclusive prefixes and writes the
 *             tile's total (the host then scans totals into tile starts);
 * bin_fill:   each chunk writes its triangles from tile_start[tile] + prefix[chunk][tile] on.
 * bin_count and bin_fill skip the tiles a view's tile mask leaves out (a reflected view renders
 * only the tiles its mirror covers).
 * Within a tile, chunks come in order and each chunk in order: setup order, which is key-id
 * order (setup.cl). */
#include "common.cl"

/* Is any pixel centre of the tile's part of the bounding box inside all three edges?
 * (Exact 64-bit test at the box corners that maximise each edge function.) */
inline int tile_touched(__global const StSetupTri* t, int x0, int y0, int x1, int y1) {
  for (int e = 0; e < 3; ++e) {
    long A = t->A[e], B = t->B[e];
    long best = t->K[e] + A * (A > 0 ? x1 : x0) + B * (B > 0 ? y1 : y0);
    if (best < 0) return 0;
  }
  return 1;
}

/* Calls BODY(tile index) for every tile the triangle touches, in row-major order, among the
 * tiles whose `tile_mask` byte is set (every tile when tile_mask is 0: a view with no mask). */
#define FOR_EACH_TOUCHED_TILE(t, tiles_x, tile_mask, BODY)                       \
  {                                                                             \
    int tx0_ = (t)->bbox[0] >> ST_TILE_SHIFT, ty0_ = (t)->bbox[1] >> ST_TILE_SHIFT; \
    int tx1_ = (t)->bbox[2] >> ST_TILE_SHIFT, ty1_ = (t)->bbox[3] >> ST_TILE_SHIFT; \
    int single_ = (tx0_ == tx1_ && ty0_ == ty1_);                               \
    for (int ty_ = ty0_; ty_ <= ty1_; ++ty_)                                    \
      for (int tx_ = tx0_; tx_ <= tx1_; ++tx_) {                                \
        int px0_ = max((t)->bbox[0], tx_ * ST_TILE);                             \
        int py0_ = max((t)->bbox[1], ty_ * ST_TILE);                             \
        int px1_ = min((t)->bbox[2], tx_ * ST_TILE + ST_TILE - 1);               \
        int py1_ = min((t)->bbox[3], ty_ * ST_TILE + ST_TILE - 1);               \
        uint tile_ = (uint)(ty_ * (tiles_x) + tx_);                             \
        if ((!(tile_mask) || (tile_mask)[tile_]) &&                             \
            (single_ || tile_touched((t), px0_, py0_, px1_, py1_))) {           \
          BODY;                                                                 \
        }                                                                       \
      }                                                                         \
  }

/* bounds[c] for c = 0..chunks: the first triangle of chunk c (bounds[chunks] = count), from the
 * exclusive prefix of the work (count + 1 entries; every triangle's work is at least 1, so the
 * prefix rises strictly). */
__kernel void bin_bounds(__global const uint* work_start, uint count, uint chunks, __global uint* bounds) {
  uint c = get_global_id(0);
  if (c > chunks) return;
  ulong total = count ? work_start[count] : 0;
  ulong target = (total * c + chunks - 1) / chunks; /* ⌈c·W/C⌉ */
  uint lo = 0, hi = count; /* the first i with work_start[i] ≥ target */
  while (lo < hi) {
    uint mid = lo + (hi - lo) / 2;
    if (work_start[mid] < target) lo = mid + 1;
    else hi = mid;
  }
  bounds[c] = c == chunks ? count : lo;
}

__kernel void bin_count(__global const StSetupTri* tris, __global const uint* bounds, uint tiles_x,
                        uint tiles, __global const uchar* tile_mask_buf, uint use_mask, __global uint* counts) {
  __global const uchar* tile_mask = use_mask ? tile_mask_buf : 0;
  /* launched with exactly `chunks` work-items (even when there are no triangles: the zeroing
   * matters) */
  uint c = get_global_id(0);
  __global uint* row = counts + (size_t)c * tiles;
  for (uint t = 0; t < tiles; ++t) row[t] = 0;
  uint begin = bounds[c], end = bounds[c + 1];
  for (uint i = begin; i < end; ++i) {
    __global const StSetupTri* t = tris + i;
    FOR_EACH_TOUCHED_TILE(t, tiles_x, tile_mask, row[tile_] += 1);
  }
}

__kernel void bin_offsets(__global uint* counts, uint chunks, uint tiles, __global uint* totals) {
  uint tile = get_global_id(0);
  if (tile >= tiles) return;
  uint acc = 0;
  for (uint c = 0; c < chunks; ++c) {
    size_t k = (size_t)c * tiles + tile;
    uint n = counts[k];
    counts[k] = acc;
    acc += n;
  }
  totals[tile] = acc;
}

__kernel void bin_fill(__global const StSetupTri* tris, __global const uint* bounds, uint tiles_x,
                       uint tiles, __global const uchar* tile_mask_buf, uint use_mask, __global uint* prefix,
                       __global const uint* tile_start, __global uint* bins) {
  __global const uchar* tile_mask = use_mask ? tile_mask_buf : 0;
  uint c = get_global_id(0);
  uint begin = bounds[c], end = bounds[c + 1];
  __global uint* cursor = prefix + (size_t)c * tiles; /* advanced in place: this chunk's own */
  for (uint i = begin; i < end; ++i) {
    __global const StSetupTri* t = tris + i;
    FOR_EACH_TOUCHED_TILE(t, tiles_x, tile_mask, {
      bins[tile_start[tile_] + cursor[tile_]++] = i;
    });
  }
}
