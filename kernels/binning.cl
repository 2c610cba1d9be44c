/* strata — binning of setup triangles into 16×16 screen tiles, in setup (key-id) order, without
 * atomics: the triangles are cut into contiguous chunks, one work-item per chunk, of about equal
 * work (the tiles their bounding boxes span, scanned: a few large triangles weigh as much as
 * thousands of small ones).
 *
 * bin_bounds: chunk c's triangles are those whose work prefix falls in [c·W/C, (c+1)·W/C);
 * bin_count:  counts[chunk][tile] = how many of the chunk's triangles touch the tile;
 * bin_offsets: per tile, turns the column counts[·][tile] into exclusive prefixes and writes the
 *             tile's total (the host then scans totals into tile starts);
 * bin_fill:   each chunk writes its triangles from tile_start[tile] + prefix[chunk][tile] on
 *             (its row of prefixes made absolute first: one load an entry fewer).
 * bin_count and bin_fill skip the tiles a view's tile mask leaves out (a reflected view renders
 * only the tiles its mirror covers).
 * Within a tile, chunks come in order and each chunk in order: setup order, which is key-id
 * order (setup.cl). */
#include "common.cl"

/* The tiles a triangle's bounding box spans (tx0 … tx1, ty0 … ty1). */
typedef struct {
  int tx0, ty0, tx1, ty1;
} TileSpan;

/* From setup's tile span words (setup.cl tile_span_words): 8 bytes a record, so that binning reads
 * a record's 64 bytes only when it spans more than one tile. */
inline TileSpan tile_span(uint2 w) {
  TileSpan s = {(int)(w.x & 0xffffu), (int)(w.y & 0xffffu), (int)(w.x >> 16), (int)(w.y >> 16)};
  return s;
}

/* The first tile of a span (its top-left), as an index into the image's tiles, and the offset
 * from it of touch bit d's tile (bit (ty − ty0)·2 + (tx − tx0) of a span of up to 2 × 2 tiles). */
inline uint span_first_tile(uint2 w, uint tiles_x) { return (w.y & 0xffffu) * tiles_x + (w.x & 0xffffu); }
inline uint touch_bit_offset(uint d, uint tiles_x) { return (d >> 1) * tiles_x + (d & 1u); }

/* The tiles of row ty that the triangle touches, [*lo, *hi] (empty when *lo > *hi): those where
 * each edge, at the corner of the tile's part of the bounding box that maximises it, is ≥ 0 (an
 * exact 64-bit test of that corner's pixel centre; with `samples`, a multisample view, plus the
 * slack of a sample up to 8/16 pixel off the centre, tile_cover_at's). Along the row an edge's
 * value there is E = K + A·x exactly (record_edge_at; K its value at x = 0 and the row's
 * maximising y), with x = min(bbox x1, 16 tx + 15) for A > 0 and x = max(bbox x0, 16 tx) for
 * A < 0, both rising with tx: so E ≥ 0 on a suffix of the row (A > 0) or a prefix (A < 0), each
 * found by one floor division, and all three edges on an interval, with no test a tile (a large
 * triangle spans hundreds of tiles). A span of one tile is that tile, untested. */
inline void touched_row(__global const StSetupTri* t, const TileSpan* s, int ty, uint samples, int* lo, int* hi) {
  *lo = s->tx0;
  *hi = s->tx1;
  if (s->tx0 == s->tx1 && s->ty0 == s->ty1) return;
  const long py0 = max((int)t->bbox[1], ty * ST_TILE), py1 = min((int)t->bbox[3], ty * ST_TILE + ST_TILE - 1);
  const long bx0 = t->bbox[0], bx1 = t->bbox[2];
  for (int e = 0; e < 3; ++e) {
    long A, B;
    record_edge_steps(t, e, &A, &B);
    long K = record_edge_at(t, e, A, B, 0, B > 0 ? py1 : py0);
    if (samples) K += sample_slack(A, B);
    if (A > 0) { /* K + A·x ≥ 0 from x = ⌈−K / A⌉ on */
      const long xmin = -floor_div_l(K, A);
      if (bx1 < xmin) *hi = -1;
      else *lo = max(*lo, (int)max(-((15 - xmin) >> 4), (long)s->tx0)); /* the first tile whose 16 tx + 15 ≥ xmin */
    } else if (A < 0) { /* up to x = ⌊K / −A⌋ */
      const long xmax = floor_div_l(K, -A);
      if (bx0 > xmax) *hi = -1;
      else *hi = min(*hi, (int)min(xmax >> 4, (long)s->tx1)); /* the last tile whose 16 tx ≤ xmax */
    } else if (K < 0) {
      *hi = -1;
    }
  }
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

/* touch[i], from setup_emit (setup.cl x_touch): for a span of at most 2 × 2 tiles, which of them
 * triangle i touches (bit (ty − ty0)·2 + (tx − tx0)), ST_TOUCH_WALK for a larger span or a
 * clipped triangle's record (setup's scalar path leaves those to bin_count). bin_count counts
 * from the bits without reading the record, leaves out the tiles a view's mask leaves out, and
 * writes back the bits bin_fill takes, so that bin_fill neither reads the record nor repeats the
 * edge tests either (ST_TOUCH_WALK only where bin_fill walks the span). */
__kernel void bin_count(__global const StSetupTri* tris, __global const uint2* spans, __global const uint* bounds, uint tiles_x,
                        uint tiles, __global const uchar* tile_mask_buf, uint use_mask, uint samples,
                        __global uint* counts, __global uchar* touch) {
  __global const uchar* tile_mask = use_mask ? tile_mask_buf : 0;
  /* launched with exactly `chunks` work-items (even when there are no triangles: the zeroing
   * matters) */
  uint c = get_global_id(0);
  __global uint* row = counts + (size_t)c * tiles;
  for (uint t = 0; t < tiles; ++t) row[t] = 0;
  uint begin = bounds[c], end = bounds[c + 1];
  for (uint i = begin; i < end; ++i) {
    uint bits = touch[i];
    if (bits != ST_TOUCH_WALK) {
      const uint k0 = span_first_tile(spans[i], tiles_x);
      if (!tile_mask) {
        for (uint b = bits; b; b &= b - 1) row[k0 + touch_bit_offset(__builtin_ctz(b), tiles_x)] += 1;
        continue;
      }
      for (uint b = bits; b; b &= b - 1) {
        const uint d = __builtin_ctz(b), k = k0 + touch_bit_offset(d, tiles_x);
        if (!tile_mask[k]) bits &= ~(1u << d);
        else row[k] += 1;
      }
      touch[i] = (uchar)bits;
      continue;
    }
    TileSpan sp = tile_span(spans[i]);
    __global const StSetupTri* t = tris + i;
    const int small = sp.tx1 - sp.tx0 <= 1 && sp.ty1 - sp.ty0 <= 1;
    bits = 0;
    for (int ty = sp.ty0; ty <= sp.ty1; ++ty) {
      int lo, hi;
      touched_row(t, &sp, ty, samples, &lo, &hi);
      for (int tx = lo; tx <= hi; ++tx) {
        const int k = ty * (int)tiles_x + tx;
        if (tile_mask && !tile_mask[k]) continue;
        row[k] += 1;
        if (small) bits |= 1u << ((ty - sp.ty0) * 2 + (tx - sp.tx0));
      }
    }
    if (small) touch[i] = (uchar)bits;
  }
}

/* A work-item takes BIN_OFFSETS_TILES consecutive tiles, as one vector down the chunks' rows (one
 * work-item a tile walked a column of scattered words: 0.17 ms for the 3072 tiles of 1024 × 768). */
#define BIN_OFFSETS_TILES 16
__kernel void bin_offsets(__global uint* counts, uint chunks, uint tiles, __global uint* totals) {
  const uint t0 = get_global_id(0) * BIN_OFFSETS_TILES;
  if (t0 >= tiles) return;
  if (t0 + BIN_OFFSETS_TILES <= tiles) {
    uint16 acc = (uint16)0;
    for (uint c = 0; c < chunks; ++c) {
      __global uint* row = counts + (size_t)c * tiles + t0;
      const uint16 n = vload16(0, row);
      vstore16(acc, 0, row);
      acc += n;
    }
    vstore16(acc, 0, totals + t0);
    return;
  }
  for (uint tile = t0; tile < tiles; ++tile) { /* the last, partial group */
    uint acc = 0;
    for (uint c = 0; c < chunks; ++c) {
      size_t k = (size_t)c * tiles + tile;
      uint n = counts[k];
      counts[k] = acc;
      acc += n;
    }
    totals[tile] = acc;
  }
}

__kernel void bin_fill(__global const StSetupTri* tris, __global const uint2* spans, __global const uint* bounds, uint tiles_x,
                       uint tiles, __global const uchar* tile_mask_buf, uint use_mask, uint samples,
                       __global const uchar* touch, __global uint* prefix, __global const uint* tile_start,
                       __global uint* bins) {
  __global const uchar* tile_mask = use_mask ? tile_mask_buf : 0;
  uint c = get_global_id(0);
  uint begin = bounds[c], end = bounds[c + 1];
  __global uint* cursor = prefix + (size_t)c * tiles; /* advanced in place: this chunk's own */
  for (uint k = 0; k < tiles; ++k) cursor[k] += tile_start[k]; /* from the chunk's place in the tile to the bins' */
  for (uint i = begin; i < end; ++i) {
    const uint bits = touch[i];
    if (bits != ST_TOUCH_WALK) { /* bin_count's tests, in the same row-major order */
      const uint k0 = span_first_tile(spans[i], tiles_x);
      for (uint b = bits; b; b &= b - 1) {
        const uint k = k0 + touch_bit_offset(__builtin_ctz(b), tiles_x);
        bins[cursor[k]++] = i;
      }
      continue;
    }
    __global const StSetupTri* t = tris + i; /* read only for a span of more than 2 × 2 tiles */
    TileSpan sp = tile_span(spans[i]);
    for (int ty = sp.ty0; ty <= sp.ty1; ++ty) {
      int lo, hi;
      touched_row(t, &sp, ty, samples, &lo, &hi);
      for (int tx = lo; tx <= hi; ++tx) {
        const uint k = (uint)(ty * (int)tiles_x + tx);
        if (tile_mask && !tile_mask[k]) continue;
        bins[cursor[k]++] = i;
      }
    }
  }
}
