/* strata — abuffer, the exact method: every fragment of each pixel composited in the key's
 * order, in one pass with no fragment storage (host/methods/abuffer.cpp). */
#include "tile.cl"

/* The exact method, one work-item per tile, with no fragment storage: the tile's triangles
 * sorted by their depth planes at the centre of each one's bounding box within the tile (then
 * by id) and composited front to back in that order, one row segment of ST_ROW_W lanes at a time
 * (segments outer, the row's triangles inner), so that the segment's (colour, transmittance), the
 * last key and ST_HOLD fragments held back stay in registers. That is each pixel's key order
 * unless two of its triangles' planes cross inside the tile, or their reference points rank them
 * otherwise; holding fragments back puts one that arrives up to ST_HOLD places late in front of
 * them. Each lane checks that every fragment's key (depth, id) comes after the one composited
 * before it; each lane that saw a fragment out of order is composited again on its own, from its
 * fragments gathered into private memory and sorted by the key. Both paths use composite_pixel's
 * operations in the key order, so they give its bits, whatever the width, the order or ST_HOLD.
 * Writes the tile's coverage statistics and ST_TS_WON = 0; when the tile has more than
 * ST_TILE_SORT_MAX triangles, nothing but zeros and ST_TS_WON = 1: the host then composites those
 * tiles from fragment lists (raster_count, raster_composite with only_flagged). */

/* The row width (lanes.cl): a tile row is composited as 16 / ST_ROW_W segments of ST_ROW_W lanes,
 * so that the segment's state (accumulator, transmittance, last key, the held-back fragments:
 * 7 + 6·ST_HOLD vectors, and the masks) fits the device's registers. */
#define X_SEGMENTS (ST_TILE / ST_ROW_W)
/* Fragments held back per lane (0, 1 or 2), from the host: as many as the registers hold with
 * the row's state (DeviceInfo::held_back). */
#ifndef ST_HOLD
#define ST_HOLD 1
#endif

/* Key order of the lanes: (z, id) before (lz, lid). */
inline XI key_before(XF z, XU id, XF lz, XU lid) {
  return isless(z, lz) | (isequal(z, lz) & (id < lid));
}

/* An entry of a tile's sorted triangles, as the per-row lists hold it. */
#if ST_TILE_SORT_MAX > 256
typedef ushort TileEntry;
#else
typedef uchar TileEntry;
#endif

/* An entry's covered lanes in a row segment, as bits (lane i: bit i). */
#if ST_ROW_W == 8
typedef uchar SegmentBits;
#else
typedef ushort SegmentBits;
#endif

/* The most fragments of a tile that raster_exact shades ahead, packed (SortedTile::pos). */
#define ST_SHADE_AHEAD_MAX 2048
#define ST_SHADE_AHEAD_SIZE (ST_PACK_LEAD + ST_SHADE_AHEAD_MAX + ST_TILE)
/* The most sample positions of the multisample pass (RenderOptions::samples). */
#define ST_MAX_SAMPLES 16

/* A tile's covering triangles as the exact pass keeps them (one work-item's private memory), in
 * bin (key-id) order a = 0 … n − 1: per edge the value at the first covered row's lane 0 and the
 * steps (0, 0, 0 for an edge containing the tile), the rows and columns, and for a material shaded
 * alike at every pixel (unlit, no reflection) its premultiplied colour; `order` lists them
 * sorted by their depth at the centre of their bounding box within the tile. */
typedef struct {
  int ke[3][ST_TILE_SORT_MAX], ka[3][ST_TILE_SORT_MAX], kb[3][ST_TILE_SORT_MAX];
  uint span[ST_TILE_SORT_MAX]; /* j0 | j1 << 8 | x0 << 16 | x1 << 24 */
  uint tri[ST_TILE_SORT_MAX];
  float fr[ST_TILE_SORT_MAX], fg[ST_TILE_SORT_MAX], fb[ST_TILE_SORT_MAX], fa[ST_TILE_SORT_MAX];
  int flat[ST_TILE_SORT_MAX];
  int inside[ST_TILE_SORT_MAX]; /* every edge contains the tile's rows j0 … j1: columns decide */
#if ST_TINT
  float tr[ST_TILE_SORT_MAX], tg[ST_TILE_SORT_MAX], tb[ST_TILE_SORT_MAX]; /* the material's filter */
#endif
  uint order[ST_TILE_SORT_MAX];
  uint n;
  /* per row segment (row j's segment k is j · X_SEGMENTS + k), in `order`, the entries that
   * cover a pixel centre of it, with those pixels (bits); for the multisample pass, the entries
   * that cover a sample of it, with the pixels that have one covered */
  TileEntry row[ST_TILE * X_SEGMENTS][ST_TILE_SORT_MAX];
  SegmentBits bits[ST_TILE * X_SEGMENTS][ST_TILE_SORT_MAX];
  uint row_n[ST_TILE * X_SEGMENTS];
  /* Shading ahead (shade_ahead): an entry shaded per pixel whose covered pixels fill its row
   * segments' lanes poorly has them packed, in row order, at pbase[a] … pbase[a] + pcount[a] − 1
   * of pos (row << 4 | column) and shaded ST_ROW_W at a time into the premultiplied colours
   * pr, pg, pb, pa; lane i of segment seg's entry q has colour from[seg][q] + i there. pbase[a] < 0:
   * the entry is shaded per segment (flat, a reflecting mirror, its lanes full, or no room). */
  int pbase[ST_TILE_SORT_MAX];
  TileEntry ahead[ST_TILE_SORT_MAX]; /* in `order` */
  uint ahead_n, packed_n; /* the packed entries, their pixels */
  ushort pcount[ST_TILE_SORT_MAX];
  ushort from[ST_TILE * X_SEGMENTS][ST_TILE_SORT_MAX];
  int rem[ST_TILE_SORT_MAX][3]; /* the multisample pass: edge_remainders of each entry */
  uchar pos[ST_SHADE_AHEAD_MAX + ST_TILE];
  /* a segment's lanes load a run of these from up to ST_ROW_W − 1 before its first pixel's to
   * ST_ROW_W − 1 past its last: ST_PACK_LEAD zeros lead, ST_TILE follow the packed_n pixels */
  float pr[ST_SHADE_AHEAD_SIZE], pg[ST_SHADE_AHEAD_SIZE], pb[ST_SHADE_AHEAD_SIZE], pa[ST_SHADE_AHEAD_SIZE];
} SortedTile;


/* Keeps triangle t (setup index ti) as entry a of the tile: its columns x0 … x1 and rows j0 … j1
 * of the tile, its edges there as tile_edges_at gives them (k, A, B). */
__attribute__((always_inline)) inline void keep_triangle(SortedTile* st, uint a, __global const StSetupTri* t,
                                                         uint ti, int x0, int x1, int j0, int j1, const int* k,
                                                         const int* A, const int* B, const ShadeInputs* in) {
  /* tile_edges_at zeroes the value and both steps of an edge that contains the rows */
  st->inside[a] = (k[0] | k[1] | k[2] | A[0] | A[1] | A[2] | B[0] | B[1] | B[2]) == 0;
  for (int e = 0; e < 3; ++e) {
    st->ke[e][a] = k[e];
    st->ka[e][a] = A[e];
    st->kb[e][a] = B[e];
  }
  st->span[a] = (uint)j0 | (uint)j1 << 8 | (uint)x0 << 16 | (uint)x1 << 24;
  st->tri[a] = ti;
  FlatColour fc = flat_colour(t, in);
  st->flat[a] = fc.flat;
  st->fr[a] = fc.c.x;
  st->fg[a] = fc.c.y;
  st->fb[a] = fc.c.z;
  st->fa[a] = fc.c.w;
  st->pbase[a] = fc.flat || fc.reflects ? -1 : 0; /* 0: may be packed (sort_tile decides) */
#if ST_TINT
  float3 filter = material_filter(t, in);
  st->tr[a] = filter.x;
  st->tg[a] = filter.y;
  st->tb[a] = filter.z;
#endif
}

/* A row's covered lanes among `cols` for an entry's edges at that row (e0 + ea0 … at its lanes,
 * the values cover_row reaches): at the pixel centres, or with `samples` (the multisample pass)
 * at any sample position whose edge steps are step[k][e] (sample_mask's operations); `inside`:
 * every edge contains the rows, the columns decide. At the tile's 16 lanes (list_rows) and at the
 * row width's (list_segments). */
#define ST_ROW_COVER(T, name)                                                                                   \
  __attribute__((always_inline)) inline T name(T cols, int inside, uint samples, const int(*step)[3], int e0,  \
                                               int e1, int e2, T ea0, T ea1, T ea2) {                          \
    if (inside) return cols;                                                                                  \
    if (samples == 0) return cols & ((T)e0 + ea0 >= 0) & ((T)e1 + ea1 >= 0) & ((T)e2 + ea2 >= 0);             \
    T any = (T)0;                                                                                             \
    for (uint k = 0; k < samples; ++k)                                                                        \
      any |= ((T)(e0 + step[k][0]) + ea0 >= 0) & ((T)(e1 + step[k][1]) + ea1 >= 0) &                          \
             ((T)(e2 + step[k][2]) + ea2 >= 0);                                                               \
    return cols & any;                                                                                        \
  }
ST_ROW_COVER(int16, row_cover16)
#if ST_ROW_W == 8
ST_ROW_COVER(int8, row_cover8)
#endif
#undef ST_ROW_COVER

/* Entry a's rows j0 … j1 (span sp) into the row segments' lists: each row's covered lanes, the
 * tile's 16 at once (the values cover_row reaches by adding the steps row by row), and the entry
 * in each segment with one (covered: row_cover16). Also the covered pixels packed from `packed` on for shade_ahead, a run a row
 * (pack_run; a sample pattern may leave a lane inside the run uncovered, shaded all the same),
 * while they fit and unless they fill the entry's segments (then pbase[a] = −1). Returns where
 * the next entry's pixels go. The entries that are not to be packed take list_segments. */
__attribute__((always_inline)) inline uint list_rows(SortedTile* st, uint a, uint j0, uint j1, uint sp, uint packed,
                                                   uint samples, const int (*step)[3]) {
  const int16 cols = (LANES16 >= (int)((sp >> 16) & 0xFF)) & (LANES16 <= (int)(sp >> 24));
  const int inside = st->inside[a];
  const int16 ea0 = st->ka[0][a] * LANES16, ea1 = st->ka[1][a] * LANES16, ea2 = st->ka[2][a] * LANES16;
  int e0 = st->ke[0][a], e1 = st->ke[1][a], e2 = st->ke[2][a];
  int pack = 1;
  const uint base = packed;
  uint o = packed, segments = 0; /* the entry's pixels packed so far, the segments it covers */
  for (uint j = j0; j <= j1; ++j) {
    const int16 m = row_cover16(cols, inside, samples, step, e0, e1, e2, ea0, ea1, ea2);
    e0 += st->kb[0][a];
    e1 += st->kb[1][a];
    e2 += st->kb[2][a];
    const uint b = lane_bits16(m);
    if (o + ST_TILE > ST_SHADE_AHEAD_MAX) pack = 0; /* no room: this entry is shaded per segment */
    const uint ro = o;
    uint c0 = 0, run = 0;
    if (pack) {
      c0 = pack_run(st->pos, o, j, b, &run);
      o += run;
    }
    for (uint k = 0; k < X_SEGMENTS; ++k) { /* written always, kept if any (no branch to mispredict) */
      const uint sb = (b >> (k * ST_ROW_W)) & ((1u << ST_ROW_W) - 1u);
      const uint seg = j * X_SEGMENTS + k, at = st->row_n[seg];
      st->row[seg][at] = (TileEntry)a;
      st->bits[seg][at] = (SegmentBits)sb;
      st->row_n[seg] = at + (sb != 0);
      if (pack) {
        /* lane i of the segment is packed pixel ro + (k·ST_ROW_W + i − c0), after the lead */
        st->from[seg][at] = (ushort)(ST_PACK_LEAD + ro + k * ST_ROW_W - c0);
        segments += sb != 0;
      }
    }
  }
  /* packed unless its pixels fill its segments' lanes (then packing gains nothing; leaving
   * the entries that fill three quarters or more to shade per segment measured slower on the
   * demo scene than packing them) */
  if (pack && o - base < segments * ST_ROW_W) {
    st->ahead[st->ahead_n++] = (TileEntry)a;
    st->pbase[a] = (int)base;
    st->pcount[a] = (ushort)(o - base);
    return o;
  }
  st->pbase[a] = -1;
  return packed;
}

/* list_rows for an entry that is not packed, a segment at a time: only the segments its columns
 * reach (a small triangle's are one of the two at row width 8), each row's lanes tested at
 * ST_ROW_W lanes (lane i of segment k holds A·(k·ST_ROW_W + i), the values cover_row reaches, so
 * the same masks). */
__attribute__((always_inline)) inline void list_segments(SortedTile* st, uint a, uint j0, uint j1, uint sp,
                                                        uint samples, const int (*step)[3]) {
  const int x0 = (int)((sp >> 16) & 0xFF), x1 = (int)(sp >> 24);
  const int inside = st->inside[a];
  for (int k = x0 / ST_ROW_W; k <= x1 / ST_ROW_W; ++k) {
    const XI lanes = XLANES + k * ST_ROW_W;
    const XI cols = (lanes >= x0) & (lanes <= x1);
    const XI ea0 = st->ka[0][a] * lanes, ea1 = st->ka[1][a] * lanes, ea2 = st->ka[2][a] * lanes;
    int e0 = st->ke[0][a], e1 = st->ke[1][a], e2 = st->ke[2][a];
    for (uint j = j0; j <= j1; ++j) {
      const XI m = X_(row_cover)(cols, inside, samples, step, e0, e1, e2, ea0, ea1, ea2);
      e0 += st->kb[0][a];
      e1 += st->kb[1][a];
      e2 += st->kb[2][a];
      const uint sb = X_(lane_bits)(m);
      const uint seg = j * X_SEGMENTS + (uint)k, at = st->row_n[seg];
      st->row[seg][at] = (TileEntry)a; /* written always, kept if any (no branch to mispredict) */
      st->bits[seg][at] = (SegmentBits)sb;
      st->row_n[seg] = at + (sb != 0);
    }
  }
}

/* keys[0 … n) in ascending order by insertion: each key moves past the larger ones before it. */
inline void insertion_sort(ulong* keys, uint n) {
  for (uint q = 1; q < n; ++q) {
    ulong k = keys[q];
    uint p = q;
    for (; p > 0 && keys[p - 1] > k; --p) keys[p] = keys[p - 1];
    keys[p] = k;
  }
}

/* keys[0 … n) (ordered depth bits << 32 | entry: distinct) in ascending order, through tmp (both
 * ST_TILE_SORT_MAX long); returns the array that holds the result. A radix sort of the top 16
 * depth bits above lo (the keys' least; hi their greatest), eight bits a pass from the lowest of
 * them (all bits when hi − lo has fewer), each pass counting the keys per digit and scattering
 * them stably; then insertion, which moves only keys whose depths lie within 1/65536 of the
 * tile's range of one another: a pass over the keys, and a few moves, where a third radix pass
 * over the lowest byte was two fifths of the sort on the bunny (its tiles hold ~250 triangles
 * over 2^20 or so ordered steps). Many depths that close (40 sheets 10^-6 apart before a far
 * floor) cost the insertion their square, 256 keys at most; an order left approximate instead
 * sent every such lane to the re-sort. Few keys: insertion alone. */
inline ulong* radix_sort(ulong* keys, ulong* tmp, uint n, uint lo, uint hi) {
  if (n <= 32) {
    insertion_sort(keys, n);
    return keys;
  }
  const uint bits = 32 - clz(hi - lo), drop = bits > 16 ? bits - 16 : 0;
  for (uint shift = drop; shift < bits; shift += 8) {
    uint start[256];
    for (int k = 0; k < 256; ++k) start[k] = 0;
    for (uint q = 0; q < n; ++q) ++start[(((uint)(keys[q] >> 32) - lo) >> shift) & 0xFFu];
    uint sum = 0;
    for (int k = 0; k < 256; ++k) {
      uint c = start[k];
      start[k] = sum;
      sum += c;
    }
    for (uint q = 0; q < n; ++q) tmp[start[(((uint)(keys[q] >> 32) - lo) >> shift) & 0xFFu]++] = keys[q];
    ulong* t = keys;
    keys = tmp;
    tmp = t;
  }
  if (drop) insertion_sort(keys, n);
  return keys;
}

/* A float's bits mapped so that unsigned order is numeric order. */
inline uint ordered_bits(float f) {
  uint b = as_uint(f);
  return (b & 0x80000000u) ? ~b : b | 0x80000000u;
}

/* The tile's covering triangles, sorted by the depth at the centre of each one's bounding box
 * within the tile (equal depths in bin order, which is id order): the tile's centre for a
 * triangle over all of it, a point near a small one (its plane extrapolated to the tile's centre
 * may be far from any depth it has); then each row's list of the entries spanning it, in that
 * order. Returns 0 when the tile has more than ST_TILE_SORT_MAX bin entries. The order only
 * decides which lanes composite in the fast path: every order gives the same bits. */
inline int sort_tile(SortedTile* st, __global const StSetupTri* tris, __global const uint* bins,
                     __global const uint* tile_start, uint tile, int tx0, int ty0, const ShadeInputs* in,
                     uint samples, int16 sample_x, int16 sample_y) {
  ulong keys[ST_TILE_SORT_MAX], tmp[ST_TILE_SORT_MAX]; /* ordered depth << 32 | entry */
  uint n = 0, lo = 0xFFFFFFFFu, hi = 0; /* the keys' least and greatest ordered depth */
  const uint b_end = tile_start[tile + 1];
  /* more bin entries than the arrays hold: nearly every one covers (binning tests the edges of a
   * box over several tiles, setup the centres of a small one), so the walk would only find out
   * at entry ST_TILE_SORT_MAX + 1, after keeping as many */
  if (b_end - tile_start[tile] > ST_TILE_SORT_MAX) return 0;
  for (uint b = tile_start[tile]; b < b_end; ++b) {
    uint ti = bins[b];
    __global const StSetupTri* t = tris + ti;
    prefetch_record_ahead(tris, bins, b, b_end);
    /* tile_cover_at's cover, as scalars */
    const int x0 = max(t->bbox[0] - tx0, 0), x1 = min(t->bbox[2] - tx0, ST_TILE - 1);
    const int j0 = max(t->bbox[1] - ty0, 0), j1 = min(t->bbox[3] - ty0, ST_TILE - 1);
    int k[3], A[3], B[3];
    if (x0 > x1 || j0 > j1 || !tile_edges_at(t, tx0, ty0, j0, j1, samples, 0, 0, k, A, B)) continue;
    if (n == ST_TILE_SORT_MAX) return 0;
    uint a = n++;
    keep_triangle(st, a, t, ti, x0, x1, j0, j1, k, A, B, in);
    float rx = (float)tx0 + (float)(x0 + x1 + 1) * 0.5f, ry = (float)ty0 + (float)(j0 + j1 + 1) * 0.5f;
    float z = (t->z0 + t->zx * (rx - t->ox)) + t->zy * (ry - t->oy);
    const uint zb = ordered_bits(z);
    lo = min(lo, zb);
    hi = max(hi, zb);
    keys[a] = (ulong)zb << 32 | a;
  }
  st->n = n;
  ulong* sorted = radix_sort(keys, tmp, n, lo, hi);
  for (int k = 0; k < ST_TILE * X_SEGMENTS; ++k) st->row_n[k] = 0;
  uint packed = 0; /* pixels packed for shading ahead */
  st->ahead_n = 0;
  for (uint q = 0; q < n; ++q) {
    uint a = (uint)sorted[q], sp = st->span[a];
    st->order[q] = a;
    const uint j0 = sp & 0xFF, j1 = (sp >> 8) & 0xFF;
    int step[ST_MAX_SAMPLES][3]; /* the multisample pass: each sample's edge steps */
    if (samples) {
      edge_remainders(tris + st->tri[a], st->rem[a]);
      for (uint k = 0; k < samples; ++k)
        for (int e = 0; e < 3; ++e)
          step[k][e] = edge_sample_step(st->ka[e][a], st->kb[e][a], st->rem[a][e], ((const int*)&sample_x)[k],
                                        ((const int*)&sample_y)[k]);
    }
    if (st->pbase[a] == 0)
      packed = list_rows(st, a, j0, j1, sp, packed, samples, step);
    else
      list_segments(st, a, j0, j1, sp, samples, step);
  }
  st->packed_n = packed;
  return 1;
}

/* Every packed entry's pixels (sort_tile) shaded (shade_packed) in the order they were packed;
 * what an entry's last group stores past its pixels the next entry's overwrites. */
inline void shade_ahead(SortedTile* st, __global const StSetupTri* tris, int tx0, int ty0, const ShadeInputs* in) {
  if (st->ahead_n == 0) return;
  for (uint q = 0; q < st->ahead_n; ++q) {
    const uint a = st->ahead[q];
    const int at = ST_PACK_LEAD + st->pbase[a];
    shade_packed(tris + st->tri[a], st->pos + st->pbase[a], st->pcount[a], tx0, ty0, in, st->pr + at, st->pg + at,
                 st->pb + at, st->pa + at);
  }
  zero_packed_ends(st->pr, st->pg, st->pb, st->pa, (int)st->packed_n);
}

/* Entry q of a segment's list: its covered lanes as a mask. */
inline XI segment_mask(const SortedTile* st, int seg, uint q) {
  return (XI)0 - (((XI)(int)st->bits[seg][q] >> XLANES) & 1);
}

/* One triangle's fragments on a segment: depth, key id, premultiplied colour (r·α, g·α, b·α, α)
 * and, in the tint variant, its transmittance in r, g, b (common.cl; the alpha channel's is 1 − α). */
typedef struct {
  XF z;
  XU id;
  XF r, g, b, a;
#if ST_TINT
  XF pr, pg, pb;
#endif
} SegmentFragment;

/* Triangle t's premultiplied colour at the pixel centres (px, py), shade_row's: out of line, so
 * that a flat entry keeps the segment's state in registers (a call spills every vector register,
 * and the shading would otherwise be inlined into, and make a call of, every entry's step). */
__attribute__((noinline)) void segment_shade(__global const StSetupTri* t, XF px, float py, const ShadeInputs* in,
                                             XF* rgba) {
  X_(Rgba) s = X_(shade_row)(t, px, py, in);
  rgba[0] = s.r * s.a;
  rgba[1] = s.g * s.a;
  rgba[2] = s.b * s.a;
  rgba[3] = s.a;
}

/* Entry a's fragments on the segment at pixel centres (px, py) (entry q of segment seg's list):
 * depth_row's and depth_columns' operations for these lanes, and shade_row's colour: the flat
 * one, the one shaded ahead (the covered lanes their packed pixels'; the others whatever lies
 * beside those, never composited), or shaded here. */
__attribute__((always_inline)) inline SegmentFragment segment_fragment(const SortedTile* st, uint a,
                                                                       __global const StSetupTri* tris, XF px,
                                                                       float py, const ShadeInputs* in, int seg,
                                                                       uint q) {
  __global const StSetupTri* t = tris + st->tri[a];
  SegmentFragment f;
  XF z = (t->z0 + t->zx * (px - t->ox)) + t->zy * (py - t->oy);
  f.z = select((XF)0.0f, fmin(z, 1.0f), isgreater(z, 0.0f));
  f.id = (XU)key_id_of(t);
  if (st->flat[a]) {
    f.r = (XF)st->fr[a];
    f.g = (XF)st->fg[a];
    f.b = (XF)st->fb[a];
    f.a = (XF)st->fa[a];
  } else if (st->pbase[a] >= 0) {
    const int at = st->from[seg][q]; /* lane i's colour is at + i */
    f.r = X_VLOAD(0, st->pr + at);
    f.g = X_VLOAD(0, st->pg + at);
    f.b = X_VLOAD(0, st->pb + at);
    f.a = X_VLOAD(0, st->pa + at);
  } else {
    XF c[4];
    segment_shade(t, px, py, in, c);
    f.r = c[0];
    f.g = c[1];
    f.b = c[2];
    f.a = c[3];
  }
#if ST_TINT
  XF o = 1.0f - f.a;
  f.pr = o * st->tr[a];
  f.pg = o * st->tg[a];
  f.pb = o * st->tb[a];
#endif
  return f;
}

/* A segment's compositing state: the accumulator and transmittance, the key last composited,
 * two fragments held back (H1 before H2) so that one arriving up to two places out of order
 * still goes in front of them, the lanes that saw a fragment out of order, and the count. */
typedef struct {
  XF ar, ag, ab, aa, tr;
#if ST_TINT
  XF sr, sg, sb; /* the transmittance per colour channel; tr is the alpha channel's */
#endif
  XF last_z;
  XU last_id;
  SegmentFragment h1, h2;
  XI bad, count;
} Segment;

inline Segment segment_start(void) {
  Segment s;
  s.ar = s.ag = s.ab = s.aa = (XF)0.0f;
  s.tr = (XF)1.0f;
  s.last_z = (XF)-3.0f; /* in front of the placeholders */
  s.last_id = (XU)0;
  /* the held-back placeholders: in front of every clamped depth, and transparent (α = 0) */
#if ST_TINT
  s.sr = s.sg = s.sb = (XF)1.0f;
  SegmentFragment none = {(XF)-2.0f, (XU)0, (XF)0.0f, (XF)0.0f, (XF)0.0f, (XF)0.0f, (XF)1.0f, (XF)1.0f, (XF)1.0f};
#else
  SegmentFragment none = {(XF)-2.0f, (XU)0, (XF)0.0f, (XF)0.0f, (XF)0.0f, (XF)0.0f};
#endif
  s.h1 = none;
  s.h2 = none;
  s.h2.z = (XF)-1.0f;
  s.bad = s.count = (XI)0;
  return s;
}

/* Of a, b, c: per lane a where ta, else b where tb, else c. */
inline XF pick3(XF a, XI ta, XF b, XI tb, XF c) { return select(select(c, b, tb), a, ta); }
inline XU pick3u(XU a, XI ta, XU b, XI tb, XU c) { return select(select(c, b, tb), a, ta); }

/* The new fragment F where m covers, against the ST_HOLD held back: the front one of them is
 * composited (acc += T·E; T ·= 1 − α) and the others held back. Lanes F does not cover keep
 * what they hold and composite nothing. */
__attribute__((always_inline)) inline void segment_add(Segment* s, const SegmentFragment* f, XI m) {
  XI nm = ~m;
#if ST_HOLD == 2
  XI f1 = nm | key_before(f->z, f->id, s->h1.z, s->h1.id), f2 = nm | key_before(f->z, f->id, s->h2.z, s->h2.id);
  /* emitted E = f1 ? F : H1; then H1 = f1 ? H1 : (f2 ? F : H2), H2 = f2 ? H2 : F */
  SegmentFragment e = {select(s->h1.z, f->z, f1), select(s->h1.id, f->id, f1), select(s->h1.r, f->r, f1),
                       select(s->h1.g, f->g, f1), select(s->h1.b, f->b, f1), select(s->h1.a, f->a, f1)};
  SegmentFragment h1 = {pick3(s->h1.z, f1, f->z, f2, s->h2.z), pick3u(s->h1.id, f1, f->id, f2, s->h2.id),
                        pick3(s->h1.r, f1, f->r, f2, s->h2.r),  pick3(s->h1.g, f1, f->g, f2, s->h2.g),
                        pick3(s->h1.b, f1, f->b, f2, s->h2.b),  pick3(s->h1.a, f1, f->a, f2, s->h2.a)};
  SegmentFragment h2 = {select(f->z, s->h2.z, f2), select(f->id, s->h2.id, f2), select(f->r, s->h2.r, f2),
                        select(f->g, s->h2.g, f2), select(f->b, s->h2.b, f2), select(f->a, s->h2.a, f2)};
#if ST_TINT
  e.pr = select(s->h1.pr, f->pr, f1);
  e.pg = select(s->h1.pg, f->pg, f1);
  e.pb = select(s->h1.pb, f->pb, f1);
  h1.pr = pick3(s->h1.pr, f1, f->pr, f2, s->h2.pr);
  h1.pg = pick3(s->h1.pg, f1, f->pg, f2, s->h2.pg);
  h1.pb = pick3(s->h1.pb, f1, f->pb, f2, s->h2.pb);
  h2.pr = select(f->pr, s->h2.pr, f2);
  h2.pg = select(f->pg, s->h2.pg, f2);
  h2.pb = select(f->pb, s->h2.pb, f2);
#endif
  s->h1 = h1;
  s->h2 = h2;
#elif ST_HOLD == 1
  XI f1 = nm | key_before(f->z, f->id, s->h1.z, s->h1.id);
  /* emitted E = f1 ? F : H1; then H1 = f1 ? H1 : F */
  SegmentFragment e = {select(s->h1.z, f->z, f1), select(s->h1.id, f->id, f1), select(s->h1.r, f->r, f1),
                       select(s->h1.g, f->g, f1), select(s->h1.b, f->b, f1), select(s->h1.a, f->a, f1)};
  SegmentFragment h1 = {select(f->z, s->h1.z, f1), select(f->id, s->h1.id, f1), select(f->r, s->h1.r, f1),
                        select(f->g, s->h1.g, f1), select(f->b, s->h1.b, f1), select(f->a, s->h1.a, f1)};
#if ST_TINT
  e.pr = select(s->h1.pr, f->pr, f1);
  e.pg = select(s->h1.pg, f->pg, f1);
  e.pb = select(s->h1.pb, f->pb, f1);
  h1.pr = select(f->pr, s->h1.pr, f1);
  h1.pg = select(f->pg, s->h1.pg, f1);
  h1.pb = select(f->pb, s->h1.pb, f1);
#endif
  s->h1 = h1;
#else
  SegmentFragment e = *f;
#endif
  XF T = s->tr;
  s->bad |= m & ~key_before(s->last_z, s->last_id, e.z, e.id);
#if ST_TINT
  s->ar = select(s->ar, s->ar + s->sr * e.r, m);
  s->ag = select(s->ag, s->ag + s->sg * e.g, m);
  s->ab = select(s->ab, s->ab + s->sb * e.b, m);
  s->sr = select(s->sr, s->sr * e.pr, m);
  s->sg = select(s->sg, s->sg * e.pg, m);
  s->sb = select(s->sb, s->sb * e.pb, m);
#else
  s->ar = select(s->ar, s->ar + T * e.r, m);
  s->ag = select(s->ag, s->ag + T * e.g, m);
  s->ab = select(s->ab, s->ab + T * e.b, m);
#endif
  s->aa = select(s->aa, s->aa + T * e.a, m);
  s->tr = select(T, T * (1.0f - e.a), m);
  s->last_z = select(s->last_z, e.z, m);
  s->last_id = select(s->last_id, e.id, m);
}

/* acc += T·h; T ·= 1 − α on every lane (a placeholder adds T·0 and multiplies by 1 − 0: every
 * bit stays as it is). */
inline void segment_flush(Segment* s, const SegmentFragment* h) {
#if ST_TINT
  s->ar = s->ar + s->sr * h->r;
  s->ag = s->ag + s->sg * h->g;
  s->ab = s->ab + s->sb * h->b;
  s->sr = s->sr * h->pr;
  s->sg = s->sg * h->pg;
  s->sb = s->sb * h->pb;
#else
  s->ar = s->ar + s->tr * h->r;
  s->ag = s->ag + s->tr * h->g;
  s->ab = s->ab + s->tr * h->b;
#endif
  s->aa = s->aa + s->tr * h->a;
  s->tr = s->tr * (1.0f - h->a);
}

/* The two fragments still held back, front first, checked for order like the others. */
inline void segment_finish(Segment* s) {
#if ST_HOLD >= 1
  s->bad |= ~key_before(s->last_z, s->last_id, s->h1.z, s->h1.id);
  segment_flush(s, &s->h1);
#endif
#if ST_HOLD == 2
  s->bad |= ~key_before(s->h1.z, s->h1.id, s->h2.z, s->h2.id);
  segment_flush(s, &s->h2);
#endif
}

/* One lane's fragments, kept sorted by the key (depth, id) as they are inserted: the rare path's
 * per-pixel lists (lanes_resorted, lanes_resorted_sample). */
typedef struct {
  float z[ST_TILE_SORT_MAX];
  uint id[ST_TILE_SORT_MAX];
  float4 c[ST_TILE_SORT_MAX]; /* premultiplied colour */
#if ST_TINT
  float4 t[ST_TILE_SORT_MAX]; /* transmittance: r, g, b filtered, 1 − α */
#endif
  uint n;
} LaneFragments;

/* Lane i of fragment f into the list, by insertion. */
inline void lane_insert(LaneFragments* L, const SegmentFragment* f, int i) {
  float zi = ((const float*)&f->z)[i];
  uint pi = ((const uint*)&f->id)[i];
  uint k = L->n++;
  for (; k > 0 && (L->z[k - 1] > zi || (L->z[k - 1] == zi && L->id[k - 1] > pi)); --k) {
    L->z[k] = L->z[k - 1];
    L->id[k] = L->id[k - 1];
    L->c[k] = L->c[k - 1];
#if ST_TINT
    L->t[k] = L->t[k - 1];
#endif
  }
  L->z[k] = zi;
  L->id[k] = pi;
  L->c[k] = (float4)(((const float*)&f->r)[i], ((const float*)&f->g)[i], ((const float*)&f->b)[i],
                     ((const float*)&f->a)[i]);
#if ST_TINT
  L->t[k] = (float4)(((const float*)&f->pr)[i], ((const float*)&f->pg)[i], ((const float*)&f->pb)[i],
                     1.0f - ((const float*)&f->a)[i]);
#endif
}

/* The list composited front to back with composite_pixel's operations; returns the accumulator
 * and sets *T_out. */
inline float4 lane_composite(const LaneFragments* L, Transmit* T_out) {
  float4 acc = (float4)(0.0f);
  Transmit T = (Transmit)(1.0f);
  for (uint k = 0; k < L->n; ++k) {
    acc += T * L->c[k];
#if ST_TINT
    T *= L->t[k];
#else
    T *= 1.0f - L->c[k].w;
#endif
  }
  *T_out = T;
  return acc;
}

/* The lanes `bad` of a segment composited again, each on its own: one walk over the row's
 * entries in the sorted triangles' order (so nearly in key order) gathers every bad lane's
 * fragments into its own list, sorted by the key by insertion; each list is then composited with
 * composite_pixel's operations, into acc[i] and T[i]. One walk serves eight lanes (crossing planes
 * leave a few neighbouring lanes out of order, not one); a 16-lane segment takes a walk per half
 * that has bad lanes, so the lists stay at eight (their private memory: 8 × ST_TILE_SORT_MAX
 * fragments). Out of line: the rare path keeps its lists off the hot loop's frame, and the
 * segment's state never leaves registers. */
__attribute__((noinline)) void lanes_resorted(XI bad, const SortedTile* st, __global const StSetupTri* tris, int j,
                                              int xo, XF px, float py, const ShadeInputs* in, float4* acc,
                                              Transmit* T) {
  LaneFragments L[8];
  for (int h = 0; h < ST_ROW_W; h += 8) {
    const XI part = (XLANES >= h) & (XLANES < h + 8);
    if (!X_(any_lane)(bad & part)) continue;
    for (int i = 0; i < 8; ++i) L[i].n = 0;
    const int seg = j * X_SEGMENTS + xo / ST_ROW_W;
    for (uint q = 0; q < st->row_n[seg]; ++q) {
      uint a = st->row[seg][q];
      XI m = segment_mask(st, seg, q) & bad & part;
      if (!X_(any_lane)(m)) continue;
      SegmentFragment f = segment_fragment(st, a, tris, px, py, in, seg, q);
      for (int i = 0; i < 8; ++i)
        if (((int*)&m)[h + i]) lane_insert(&L[i], &f, h + i);
    }
    for (int i = 0; i < 8; ++i)
      if (((int*)&bad)[h + i]) acc[h + i] = lane_composite(&L[i], &T[h + i]);
  }
}

/* Lane i of the segment's state set to a lane composited on its own (by select, not through a
 * pointer: the state stays in registers). */
inline void segment_set_lane(Segment* s, int i, float4 acc, Transmit T) {
  XI at = XLANES == (XI)i;
  s->ar = select(s->ar, (XF)acc.x, at);
  s->ag = select(s->ag, (XF)acc.y, at);
  s->ab = select(s->ab, (XF)acc.z, at);
  s->aa = select(s->aa, (XF)acc.w, at);
#if ST_TINT
  s->sr = select(s->sr, (XF)T.x, at);
  s->sg = select(s->sg, (XF)T.y, at);
  s->sb = select(s->sb, (XF)T.z, at);
  s->tr = select(s->tr, (XF)T.w, at);
#else
  s->tr = select(s->tr, (XF)T, at);
#endif
}

/* The lanes of the segment that saw a fragment out of order, each composited again on its own. */
inline void segment_resort(Segment* s, const SortedTile* st, __global const StSetupTri* tris, int j, int xo, XF px,
                           float py, const ShadeInputs* in) {
  XI bad = s->bad;
  float4 acc[ST_ROW_W];
  Transmit T[ST_ROW_W];
  lanes_resorted(bad, st, tris, j, xo, px, py, in, acc, T);
  for (int i = 0; i < ST_ROW_W; ++i)
    if (((int*)&bad)[i]) segment_set_lane(s, i, acc[i], T[i]);
}

/* The segment over the background: its premultiplied colour. */
typedef struct {
  XF r, g, b, a;
} SegmentColour;

inline SegmentColour segment_over(const Segment* s, float4 background) {
  XF T = s->tr;
  SegmentColour c;
#if ST_TINT
  c.r = s->ar + s->sr * background.x;
  c.g = s->ag + s->sg * background.y;
  c.b = s->ab + s->sb * background.z;
#else
  c.r = s->ar + T * background.x;
  c.g = s->ag + T * background.y;
  c.b = s->ab + T * background.z;
#endif
  c.a = s->aa + T * background.w;
  return c;
}

/* A segment's colour into the image (pixels p … within the image's width). */
inline void colour_write(SegmentColour c, __global float4* image, size_t p, int lanes_in_image) {
  for (int h = 0; h < ST_ROW_W / 8; ++h)
    store_rgba8(X_HALF8(c.r, h), X_HALF8(c.g, h), X_HALF8(c.b, h), X_HALF8(c.a, h), image + p + 8 * h,
                lanes_in_image - 8 * h);
}

/* A tile the register pass leaves to the fragment lists: zero statistics (the count pass's) and
 * ST_TS_WON = 1. */
inline void flag_crowded_tile(__global uint* ts) {
  ts[ST_TS_FRAGMENTS] = ts[ST_TS_MAX_COUNT] = ts[ST_TS_COVERED] = ts[ST_TS_MAX_T] = 0;
  ts[ST_TS_WON] = 1;
}

/* A tile the register pass composited: its coverage statistics and ST_TS_WON = 0. */
inline void composited_tile_stats(const int16* cnt, __global uint* ts) {
  write_coverage_stats(cnt, ts);
  ts[ST_TS_WON] = 0;
  ts[ST_TS_MAX_T] = 0;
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
  SortedTile st;
  if (!sort_tile(&st, tris, bins, tile_start, tile, tx0, ty0, in, 0, (int16)0, (int16)0)) {
    flag_crowded_tile(ts);
    return;
  }
  shade_ahead(&st, tris, tx0, ty0, in);
  int16 cnt[ST_TILE];
  for (int seg = 0; seg < ST_TILE * X_SEGMENTS; ++seg) {
    const int j = seg / X_SEGMENTS, xo = (seg % X_SEGMENTS) * ST_ROW_W; /* row, first lane */
    const XI lanes = XLANES + xo;
    const XF px = X_CONV_FLOAT((XI)tx0 + lanes) + 0.5f;
    const float py = (float)(ty0 + j) + 0.5f;
    Segment s = segment_start();
    for (uint q = 0; q < st.row_n[seg]; ++q) {
      uint a = st.row[seg][q];
      XI m = segment_mask(&st, seg, q); /* never empty */
      s.count -= m; /* mask lanes are −1 */
      SegmentFragment f = segment_fragment(&st, a, tris, px, py, in, seg, q);
      segment_add(&s, &f, m);
    }
    segment_finish(&s);
    ((XI*)&cnt[j])[seg % X_SEGMENTS] = s.count;
    if (X_(any_lane)(s.bad)) segment_resort(&s, &st, tris, j, xo, px, py, in);
    if (ty0 + j < height)
      colour_write(segment_over(&s, background), image, (size_t)(ty0 + j) * width + tx0 + xo, width - tx0 - xo);
  }
  stream_fence();
  composited_tile_stats(cnt, ts);
}

/* ---- Multisample: coverage per sample, shading once per pixel (RenderOptions::samples without
 * sample_shading; docs/rasterization.md §8). ----
 *
 * raster_exact's walk over each row segment, in two steps. First every entry of the row that
 * covers any of a lane's samples (sort_tile's lists) has its colour at the pixel centres, shaded
 * ahead or here, cached in private memory in the row's order; then, for each sample position in
 * turn, the cached fragments are composited with raster_exact's operations (held back,
 * order-checked, a lane seen out of order composited again on its own), each with its coverage
 * at that sample and its depth there, over the background; the samples' colours are summed in sample order and times
 * 1/samples, the resolve's operations (resolve.cl). So each sample is the exact composite of the
 * fragments that cover it, in its own key order (Carpenter's A-buffer with the depth per sample),
 * and each pixel is their box-filtered average. The setup records' boxes reach half a pixel past
 * the centres (StSetupParams::sample_margin), and tile_cover_at keeps an edge against them. */

/* Entry a's coverage of the segment at sample (sx, sy) sixteenths of a pixel off the centres:
 * segment_mask's values with each edge's step to the sample (rem: tile.cl edge_remainders; an
 * edge kept as containing the tile has zero steps, and so a zero step). */
inline XI sample_mask(const SortedTile* st, uint a, const int* rem, int j, int xo, XI lanes, int sx, int sy) {
  uint sp = st->span[a];
  XI cols = (lanes >= (int)((sp >> 16) & 0xFF)) & (lanes <= (int)(sp >> 24));
  if (st->inside[a]) return cols;
  int d = j - (int)(sp & 0xFF);
  XI m = cols;
  for (int e = 0; e < 3; ++e) {
    int step = edge_sample_step(st->ka[e][a], st->kb[e][a], rem[e], sx, sy);
    m &= (XI)(st->ke[e][a] + st->kb[e][a] * d + st->ka[e][a] * xo + step) + st->ka[e][a] * XLANES >= 0;
  }
  return m;
}

/* Entry a's clamped depth at the lanes' sample points (px, py): segment_fragment's. */
inline XF sample_depth(__global const StSetupTri* t, XF px, float py) {
  XF z = (t->z0 + t->zx * (px - t->ox)) + t->zy * (py - t->oy);
  return select((XF)0.0f, fmin(z, 1.0f), isgreater(z, 0.0f));
}

/* The colours shaded once for a segment: per cached fragment its entry and premultiplied colour
 * (and, tinted, transmittance), in the row's order. */
typedef struct {
  TileEntry entry[ST_TILE_SORT_MAX];
  XF r[ST_TILE_SORT_MAX], g[ST_TILE_SORT_MAX], b[ST_TILE_SORT_MAX], a[ST_TILE_SORT_MAX];
#if ST_TINT
  XF pr[ST_TILE_SORT_MAX], pg[ST_TILE_SORT_MAX], pb[ST_TILE_SORT_MAX];
#endif
  uint n;
} ShadedSegment;

inline SegmentFragment cached_fragment(const ShadedSegment* c, uint k, XF z, uint id) {
  SegmentFragment f;
  f.z = z;
  f.id = (XU)id;
  f.r = c->r[k];
  f.g = c->g[k];
  f.b = c->b[k];
  f.a = c->a[k];
#if ST_TINT
  f.pr = c->pr[k];
  f.pg = c->pg[k];
  f.pb = c->pb[k];
#endif
  return f;
}

/* lanes_resorted at one sample: the bad lanes' cached fragments that cover the sample, each lane's
 * sorted by the key there by insertion and composited with composite_pixel's operations, into
 * acc[i] and T[i]; one walk over the cache per eight lanes. */
__attribute__((noinline)) void lanes_resorted_sample(XI bad, const SortedTile* st, const int (*rem)[3],
                                                     const ShadedSegment* c, __global const StSetupTri* tris, int j,
                                                     int xo, XF px, float py, int sx, int sy, float4* acc,
                                                     Transmit* T) {
  const XI lanes = XLANES + xo;
  const XF spx = px + (float)sx / 16.0f;
  const float spy = py + (float)sy / 16.0f;
  LaneFragments L[8];
  for (int h = 0; h < ST_ROW_W; h += 8) {
    const XI part = (XLANES >= h) & (XLANES < h + 8);
    if (!X_(any_lane)(bad & part)) continue;
    for (int i = 0; i < 8; ++i) L[i].n = 0;
    for (uint k = 0; k < c->n; ++k) {
      uint a = c->entry[k];
      XI m = sample_mask(st, a, rem[a], j, xo, lanes, sx, sy) & bad & part;
      if (!X_(any_lane)(m)) continue;
      __global const StSetupTri* t = tris + st->tri[a];
      SegmentFragment f = cached_fragment(c, k, sample_depth(t, spx, spy), key_id_of(t));
      for (int i = 0; i < 8; ++i)
        if (((int*)&m)[h + i]) lane_insert(&L[i], &f, h + i);
    }
    for (int i = 0; i < 8; ++i)
      if (((int*)&bad)[h + i]) acc[h + i] = lane_composite(&L[i], &T[h + i]);
  }
}

/* raster_exact with `samples` (2 … 16) sample positions, (sample_x[k], sample_y[k]) sixteenths of
 * a pixel off the centre. Tiles of more than ST_TILE_SORT_MAX triangles write ST_TS_WON = 1 and
 * nothing else, as in raster_exact: the host composites those from fragment lists, one sample at
 * a time (raster_count, raster_composite at the sample). */
__kernel void raster_exact_ms(__global const StSetupTri* tris, __global const uint* bins,
                              __global const uint* tile_start, uint tiles_x, int width, int height,
                              SHADE_INPUT_ARGS, float4 background, __global float4* image, uint samples,
                              int16 sample_x, int16 sample_y, __global uint* tile_stats) {
  uint tile = get_global_id(0);
  int tx0 = (int)(tile % tiles_x) * ST_TILE, ty0 = (int)(tile / tiles_x) * ST_TILE;
  __global uint* ts = tile_stats + ST_TILE_STATS * tile;
  ShadeInputs sin_ = SHADE_INPUTS_INIT;
  const ShadeInputs* in = &sin_;
  SortedTile st;
  if (!sort_tile(&st, tris, bins, tile_start, tile, tx0, ty0, in, samples, sample_x, sample_y)) {
    flag_crowded_tile(ts);
    return;
  }
  const int(*rem)[3] = st.rem;
  shade_ahead(&st, tris, tx0, ty0, in);
  const float scale = 1.0f / (float)samples; /* exact: a power of two */
  ShadedSegment c;
  int16 cnt[ST_TILE];
  for (int seg = 0; seg < ST_TILE * X_SEGMENTS; ++seg) {
    const int j = seg / X_SEGMENTS, xo = (seg % X_SEGMENTS) * ST_ROW_W; /* row, first lane */
    const XI lanes = XLANES + xo;
    const XF px = X_CONV_FLOAT((XI)tx0 + lanes) + 0.5f;
    const float py = (float)(ty0 + j) + 0.5f;
    /* each entry that covers a sample of a lane (sort_tile listed those), shaded once at the
     * centres (or ahead) */
    XI count = (XI)0;
    c.n = 0;
    for (uint q = 0; q < st.row_n[seg]; ++q) {
      uint a = st.row[seg][q];
      count -= segment_mask(&st, seg, q); /* a fragment is a triangle's covered pixel, shaded once */
      SegmentFragment f = segment_fragment(&st, a, tris, px, py, in, seg, q);
      uint k = c.n++;
      c.entry[k] = (TileEntry)a;
      c.r[k] = f.r;
      c.g[k] = f.g;
      c.b[k] = f.b;
      c.a[k] = f.a;
#if ST_TINT
      c.pr[k] = f.pr;
      c.pg[k] = f.pg;
      c.pb[k] = f.pb;
#endif
    }
    ((XI*)&cnt[j])[seg % X_SEGMENTS] = count;
    /* each sample: its fragments composited in its key order, summed in sample order */
    SegmentColour sum;
    for (uint k = 0; k < samples; ++k) {
      const int sx = ((const int*)&sample_x)[k], sy = ((const int*)&sample_y)[k];
      const XF spx = px + (float)sx / 16.0f;
      const float spy = py + (float)sy / 16.0f;
      Segment s = segment_start();
      for (uint q = 0; q < c.n; ++q) {
        uint a = c.entry[q];
        XI m = sample_mask(&st, a, rem[a], j, xo, lanes, sx, sy);
        if (!X_(any_lane)(m)) continue;
        __global const StSetupTri* t = tris + st.tri[a];
        SegmentFragment f = cached_fragment(&c, q, sample_depth(t, spx, spy), key_id_of(t));
        segment_add(&s, &f, m);
      }
      segment_finish(&s);
      if (X_(any_lane)(s.bad)) {
        XI bad = s.bad;
        float4 acc[ST_ROW_W];
        Transmit T[ST_ROW_W];
        lanes_resorted_sample(bad, &st, rem, &c, tris, j, xo, px, py, sx, sy, acc, T);
        for (int i = 0; i < ST_ROW_W; ++i)
          if (((int*)&bad)[i]) segment_set_lane(&s, i, acc[i], T[i]);
      }
      SegmentColour o = segment_over(&s, background);
      if (k == 0) {
        sum = o;
      } else {
        sum.r = sum.r + o.r;
        sum.g = sum.g + o.g;
        sum.b = sum.b + o.b;
        sum.a = sum.a + o.a;
      }
    }
    if (ty0 + j < height) {
      sum.r = sum.r * scale;
      sum.g = sum.g * scale;
      sum.b = sum.b * scale;
      sum.a = sum.a * scale;
      colour_write(sum, image, (size_t)(ty0 + j) * width + tx0 + xo, width - tx0 - xo);
    }
  }
  stream_fence();
  composited_tile_stats(cnt, ts);
}
