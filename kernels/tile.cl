/* strata — what every per-tile kernel shares: one triangle's coverage of a 16×16 tile, row by
 * row as int16 masks (docs/rasterization.md §4), its depth per row, the tile's coverage
 * statistics, and the shading inputs. */
#ifndef STRATA_TILE_CL
#define STRATA_TILE_CL
#include "lanes.cl"
#include "shade.cl"

/* Whether every lane of a mask is set. */
inline int all_lanes(int16 m) {
  int8 a = m.lo & m.hi;
  int4 b = a.lo & a.hi;
  int2 c = b.lo & b.hi;
  return (c.x & c.y) < 0;
}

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

/* Per edge: (F − bias) − 256·E(0, 0), the remainder of the edge's value at pixel (0, 0) in
 * sub-pixels that the floor of record_edge_at dropped, in [0, 256). */
inline void edge_remainders(__global const StSetupTri* t, int* rem) {
  for (int e = 0; e < 3; ++e) {
    long A, B;
    record_edge_steps(t, e, &A, &B);
    rem[e] = (int)(record_edge_subpixels(t, e, A, B, 0, 0) & 255);
  }
}

/* What an edge's per-pixel value K + A·i + B·j gains at the sample (sx, sy) sixteenths of a pixel
 * off the centres: ⌊(rem + 16·(A·sx + B·sy)) / 256⌋, exact (the sample lies on the 1/256 grid).
 * 0 when A = B = 0 (an edge tile_cover dropped as containing the tile). */
inline int edge_sample_step(long A, long B, int rem, int sx, int sy) {
  return (int)(((long)rem + 16 * (A * sx + B * sy)) >> 8);
}

/* tile_cover_at's edges, for the tile's rows j0 … j1 (within the triangle's box): per edge e its
 * value at the first row's lane 0 (k[e]) and its steps across (a[e]) and down (b[e]), all three
 * 0 for an edge that contains those rows of the tile. Returns 0 when an edge excludes them all.
 * The exact pass keeps these scalars per entry (no lane vectors). */
__attribute__((always_inline)) inline int tile_edges_at(__global const StSetupTri* t, int tx0, int ty0, int j0,
                                                        int j1, int all_samples, int sx, int sy, int* k, int* a,
                                                        int* b) {
  const long rows = j1 - j0;
  int rem[3] = {0, 0, 0};
  if (sx | sy) edge_remainders(t, rem);
  _Pragma("unroll") for (int e = 0; e < 3; ++e) {
    long A, B;
    record_edge_steps(t, e, &A, &B);
    long v = record_edge_at(t, e, A, B, tx0, ty0 + j0) + ((sx | sy) ? edge_sample_step(A, B, rem[e], sx, sy) : 0);
    long slack = all_samples ? sample_slack(A, B) : 0;
    long kmin = v + min(A, 0L) * (ST_TILE - 1) + min(B, 0L) * rows - slack;
    long kmax = v + max(A, 0L) * (ST_TILE - 1) + max(B, 0L) * rows + slack;
    if (kmax < 0) return 0;
    const int keep = kmin < 0;
    k[e] = keep ? (int)v : 0;
    a[e] = keep ? (int)A : 0;
    b[e] = keep ? (int)B : 0;
  }
  return 1;
}

/* tile_cover, for the multisample raster and its reference. With `all_samples` (raster_exact_ms),
 * an edge is kept or dropped against every sample position around the centres: up to 8/16 pixel
 * off, so its value there is within (|A| + |B|)/2 + 1 of the centre's. With a sample (sx, sy)
 * sixteenths of a pixel off instead (the fragment lists of one sample, Renderer::fragments), the
 * cover is that sample's, exactly. tile_cover is (0, 0, 0). Always inlined: called out of line
 * (as PoCL left it in next_covering) the cover goes through memory and the walk's constant
 * arguments are tested at run time (wboit on the bunny: a quarter of the tile pass's samples). */
__attribute__((always_inline)) inline int tile_cover_at(__global const StSetupTri* t, int tx0, int ty0, TileCover* c,
                                                        int all_samples, int sx, int sy) {
  int x0 = max(t->bbox[0] - tx0, 0), x1 = min(t->bbox[2] - tx0, ST_TILE - 1);
  c->j0 = max(t->bbox[1] - ty0, 0);
  c->j1 = min(t->bbox[3] - ty0, ST_TILE - 1);
  if (x0 > x1 || c->j0 > c->j1) return 0;
  c->colmask = (LANES16 >= x0) & (LANES16 <= x1);
  int k[3], a[3], b[3];
  if (!tile_edges_at(t, tx0, ty0, c->j0, c->j1, all_samples, sx, sy, k, a, b)) return 0;
  _Pragma("unroll") for (int e = 0; e < 3; ++e) {
    c->ea[e] = a[e] * LANES16;
    c->erow[e] = k[e];
    c->eb[e] = b[e];
  }
  return 1;
}

inline int tile_cover(__global const StSetupTri* t, int tx0, int ty0, TileCover* c) {
  return tile_cover_at(t, tx0, ty0, c, 0, 0, 0);
}

/* The next row's coverage mask at a sample, each edge moved by its step there (edge_sample_step
 * of the cover's stored steps: 0 for an edge kept as containing the tile); does not advance. */
inline int16 cover_row_at(const TileCover* c, const int* step) {
  return c->colmask & ((int16)(c->erow[0] + step[0]) + c->ea[0] >= 0) &
         ((int16)(c->erow[1] + step[1]) + c->ea[1] >= 0) & ((int16)(c->erow[2] + step[2]) + c->ea[2] >= 0);
}

/* The steps of a cover's edges to the sample (sx, sy) sixteenths of a pixel off the centres
 * (rem: edge_remainders of its triangle). */
inline void cover_sample_steps(const TileCover* c, const int* rem, int sx, int sy, int* step) {
  for (int e = 0; e < 3; ++e) step[e] = edge_sample_step(c->ea[e].s1, c->eb[e], rem[e], sx, sy);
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

/* cover_row for the tile's lanes 8h … 8h + 7 only (a triangle whose columns are all there): the
 * same values, so the same mask on those lanes; advances to the row below. */
inline int8 cover_row_half(TileCover* c, int h) {
  int8 m = (h ? c->colmask.hi : c->colmask.lo) & ((int8)c->erow[0] + (h ? c->ea[0].hi : c->ea[0].lo) >= 0) &
           ((int8)c->erow[1] + (h ? c->ea[1].hi : c->ea[1].lo) >= 0) &
           ((int8)c->erow[2] + (h ? c->ea[2].hi : c->ea[2].lo) >= 0);
  c->erow[0] += c->eb[0];
  c->erow[1] += c->eb[1];
  c->erow[2] += c->eb[2];
  return m;
}

/* Window depth of one tile row for the lanes' pixel centres, moved down by dy pixels (a sample's;
 * + 0 keeps the centre's bits). */
inline float16 depth_row_at(__global const StSetupTri* t, float16 zcol, int py, float dy) {
  float16 z = zcol + t->zy * ((((float)py + 0.5f) + dy) - t->oy);
  return select((float16)0.0f, fmin(z, 1.0f), isgreater(z, 0.0f));
}
inline float16 depth_row(__global const StSetupTri* t, float16 zcol, int py) { return depth_row_at(t, zcol, py, 0.0f); }
/* depth_row at eight of the lanes (zcol: those lanes' depth_columns), with its operations. */
inline float8 depth_row_half(__global const StSetupTri* t, float8 zcol, int py) {
  float8 z = zcol + t->zy * ((((float)py + 0.5f) + 0.0f) - t->oy);
  return select((float8)0.0f, fmin(z, 1.0f), isgreater(z, 0.0f));
}

/* z0 + zx·(x − ox) for the tile's 16 pixel-centre columns, moved right by dx pixels. */
inline float16 depth_columns_at(__global const StSetupTri* t, int tx0, float dx) {
  float16 px = (convert_float16((int16)tx0 + LANES16) + 0.5f) + dx;
  return t->z0 + t->zx * (px - t->ox);
}
inline float16 depth_columns(__global const StSetupTri* t, int tx0) { return depth_columns_at(t, tx0, 0.0f); }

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

#define SHADE_INPUT_ARGS                                                                                     \
  __global const StTriPlanes *planes, __global const float *positions, __global const float *normals,         \
      __global const uint *key_material, __global const StMaterial *materials, __global const StLight *lights, \
      __global const float *env_texels, __global const uint *key_mirror, __global const float *mirror_weight,  \
      __global const float4 *mirror_images, __global const float *uvs, __global const StTexture *textures,      \
      __global const uint *texels, StShadeParams params
#define SHADE_INPUTS_INIT                                                                               \
  {tris, planes, positions, normals, key_material, materials, lights, env_texels, key_mirror, mirror_weight, \
   mirror_images, uvs, textures, texels, params}

/* Shades one tile row whose lanes won triangles `ids` (setup indices; ST_NONE keeps `c`):
 * each distinct triangle of the row is shaded once for all 16 lanes. Straight RGBA; `key`
 * receives the winners' key ids (ST_NONE where none). */
inline Rgba16 shade_winners(__global const StSetupTri* tris, uint16 ids, float16 px, float py, const ShadeInputs* in,
                            Rgba16 c, uint16* key) {
  *key = (uint16)ST_NONE;
  int16 remaining = ids != (uint16)ST_NONE;
  while (any_lane(remaining)) {
    uint id = ST_NONE;
    for (int i = 0; i < ST_TILE && id == ST_NONE; ++i)
      if (((int*)&remaining)[i]) id = ((uint*)&ids)[i];
    int16 lanes = remaining & (ids == (uint16)id);
    __global const StSetupTri* t = tris + id;
    Rgba16 s = shade_row16(t, px, py, in);
    c.r = select(c.r, s.r, lanes);
    c.g = select(c.g, s.g, lanes);
    c.b = select(c.b, s.b, lanes);
    c.a = select(c.a, s.a, lanes);
    *key = select(*key, (uint16)key_id_of(t), lanes);
    remaining &= ~lanes;
  }
  return c;
}

/* Triangle t's material's transmittance filter (Material::transmittance; common.cl). */
inline float3 material_filter(__global const StSetupTri* t, const ShadeInputs* in) {
  __global const StMaterial* m = in->materials + in->key_material[key_id_of(t)];
  return (float3)(m->tr, m->tg, m->tb);
}

/* material_filter in the tint variant; white (unused) without it. */
inline float3 tint_filter(__global const StSetupTri* t, const ShadeInputs* in) {
#if ST_TINT
  return material_filter(t, in);
#else
  return (float3)(1.0f);
#endif
}

/* The material filters (Material::transmittance) of a row's winners `ids` (ST_NONE: white). */
inline Rgba16 filter_winners(__global const StSetupTri* tris, uint16 ids, const ShadeInputs* in) {
  Rgba16 f = {(float16)1.0f, (float16)1.0f, (float16)1.0f, (float16)1.0f};
  for (int i = 0; i < ST_TILE; ++i) {
    uint id = ((uint*)&ids)[i];
    if (id == ST_NONE) continue;
    float3 x = material_filter(tris + id, in);
    ((float*)&f.r)[i] = x.x;
    ((float*)&f.g)[i] = x.y;
    ((float*)&f.b)[i] = x.z;
  }
  return f;
}

/* The walk every per-tile kernel makes: the tile's bin in key-id order, stopping at each
 * triangle that covers the tile, then its rows:
 *
 *   BinWalk w = bin_walk(tris, bins, tile_start, tile, tx0, ty0);
 *   while (next_covering(&w))
 *     for (int j = w.c.j0; j <= w.c.j1; ++j) {
 *       int16 m = cover_row(&w.c);
 *       if (!any_lane(m)) continue;
 *       float16 z = depth_row(w.t, w.zcol, ty0 + j);
 *       ...
 *     }
 */
/* The record (one cache line) that bin entry b + 8 names, if the tile has it: a tile's records
 * are scattered over the frame's (setup order is key order, not screen order), each one read
 * first at an edge test that waits for it; fetched eight entries ahead, the misses overlap
 * (bunny, raster.exact 14.3 -> 12.1 ms). */
inline void prefetch_record_ahead(__global const StSetupTri* tris, __global const uint* bins, uint b, uint end) {
  if (b + 8 < end) __builtin_prefetch((__global const char*)(tris + bins[b + 8]));
}

typedef struct {
  __global const StSetupTri* t; /* the triangle (setup index ti) */
  uint ti;
  TileCover c;                  /* its cover of the tile */
  float16 zcol;                 /* its depth_columns */
  __global const StSetupTri* tris;
  __global const uint* bins;
  uint b, end; /* the next bin entry, the tile's last */
  int tx0, ty0;
  int sx, sy; /* a sample's offset in sixteenths of a pixel (bin_walk_sample), else 0 */
  int all_samples; /* covers kept against every sample position (bin_walk_multisample) */
} BinWalk;

inline BinWalk bin_walk(__global const StSetupTri* tris, __global const uint* bins, __global const uint* tile_start,
                        uint tile, int tx0, int ty0) {
  BinWalk w;
  w.tris = tris;
  w.bins = bins;
  w.b = tile_start[tile];
  w.end = tile_start[tile + 1];
  w.tx0 = tx0;
  w.ty0 = ty0;
  w.sx = w.sy = 0;
  w.all_samples = 0;
  return w;
}

/* The walk of a multisample pass: every triangle whose edges reach a sample position of the
 * tile (tile_cover_at's slack); the covers are the centres', each sample's mask cover_row_at. */
inline BinWalk bin_walk_multisample(__global const StSetupTri* tris, __global const uint* bins,
                                    __global const uint* tile_start, uint tile, int tx0, int ty0) {
  BinWalk w = bin_walk(tris, bins, tile_start, tile, tx0, ty0);
  w.all_samples = 1;
  return w;
}

/* The walk of one sample's coverage and depth (sx, sy sixteenths of a pixel off the centres; the
 * colour stays the centre's): the fragment lists of a multisample frame's reference. Its rows'
 * depths are depth_row_at(t, w.zcol, y, w.sy / 16). */
inline BinWalk bin_walk_sample(__global const StSetupTri* tris, __global const uint* bins,
                               __global const uint* tile_start, uint tile, int tx0, int ty0, int sx, int sy) {
  BinWalk w = bin_walk(tris, bins, tile_start, tile, tx0, ty0);
  w.sx = sx;
  w.sy = sy;
  return w;
}

/* A record whose bounding box is at most 2 × 2 pixels, all in the tile (most of a dense mesh's,
 * far away): its box (i0, j0 within the tile, w × h), which of its pixel centres are covered
 * (bit dj·2 + di) and the depths there, with tile_cover_at's and cover_row's test
 * (record_edge_at ≥ 0 for every edge, exact in 64 bits; or setup's result of it,
 * StSetupTri::centres, where setup made it: then no edge is computed) and depth_columns_at's
 * and depth_row_at's operations: the row path's fragments at a fraction of its work (no 16-lane
 * rows for a pixel or two). Only for the centres (a sample's walk takes the row path). Returns 0
 * for any other record. */
typedef struct {
  int i0, j0, w, h;
  uint covered;
  float z[4];
} SmallRecord;

__attribute__((always_inline)) inline int small_record(__global const StSetupTri* t, int tx0, int ty0,
                                                       SmallRecord* r) {
  const int4 box = convert_int4(vload4(0, t->bbox));
  r->w = box.z - box.x + 1;
  r->h = box.w - box.y + 1;
  r->i0 = box.x - tx0;
  r->j0 = box.y - ty0;
  if (r->w > 2 || r->h > 2 || (uint)r->i0 > ST_TILE - r->w || (uint)r->j0 > ST_TILE - r->h) return 0;
  const uint centres = t->centres;
  if (centres & ST_CENTRES_KNOWN) {
    r->covered = centres & 15u; /* setup's test */
  } else {
    /* each edge at the box's first pixel, then stepped by A across and B down: the same integers */
    long v[3], A[3], B[3];
    for (int e = 0; e < 3; ++e) {
      record_edge_steps(t, e, &A[e], &B[e]);
      v[e] = record_edge_at(t, e, A[e], B[e], box.x, box.y);
    }
    r->covered = 0;
    for (int dj = 0; dj < r->h; ++dj)
      for (int di = 0; di < r->w; ++di) {
        int in = 1;
        for (int e = 0; e < 3; ++e) in &= v[e] + A[e] * di + B[e] * dj >= 0;
        r->covered |= (uint)in << (dj * 2 + di);
      }
  }
  float zc[2]; /* depth_columns_at's values at the box's columns */
  for (int di = 0; di < r->w; ++di) zc[di] = t->z0 + t->zx * ((((float)(box.x + di) + 0.5f) + 0.0f) - t->ox);
  for (int dj = 0; dj < r->h; ++dj) {
    const float zr = t->zy * ((((float)(box.y + dj) + 0.5f) + 0.0f) - t->oy); /* depth_row_at's row term */
    for (int di = 0; di < r->w; ++di) {
      const float z = zc[di] + zr;
      r->z[dj * 2 + di] = isgreater(z, 0.0f) ? fmin(z, 1.0f) : 0.0f;
    }
  }
  return 1;
}

/* The covered pixels of row dj of a small record: bit di for its pixel i0 + di. */
inline uint small_row_bits(const SmallRecord* sr, int dj) { return (sr->covered >> (2 * dj)) & 3u; }

/* Those pixels (small_row_bits) as a row mask of the tile's 16 lanes. */
inline int16 small_row_mask(const SmallRecord* sr, uint row) {
  return ((LANES16 == (int16)sr->i0) & (int16)(row & 1u ? -1 : 0)) |
         ((LANES16 == (int16)(sr->i0 + 1)) & (int16)(row & 2u ? -1 : 0));
}

/* Row dj of a small record as the row path has it: the covered lanes (the mask *m; returns
 * whether there is any) and the depths at them (*z; 0 at the other lanes). */
inline int small_row(const SmallRecord* sr, int dj, int16* m, float16* z) {
  const uint row = small_row_bits(sr, dj);
  *m = small_row_mask(sr, row);
  *z = (float16)0.0f;
  for (uint bits = row; bits; bits &= bits - 1) {
    const int di = __builtin_ctz(bits);
    *z = select(*z, (float16)sr->z[dj * 2 + di], LANES16 == (int16)(sr->i0 + di));
  }
  return row != 0;
}

/* The walk's next entry, taken (w->t, w->ti) if it is a small record (small_record into *sr):
 * the fast path's step before next_covering, which takes the other entries. */
inline int next_small(BinWalk* w, SmallRecord* sr) {
  if (w->b >= w->end) return 0;
  __global const StSetupTri* t = w->tris + w->bins[w->b];
  if (!small_record(t, w->tx0, w->ty0, sr)) return 0;
  prefetch_record_ahead(w->tris, w->bins, w->b, w->end);
  w->ti = w->bins[w->b++];
  w->t = t;
  return 1;
}

inline int next_covering(BinWalk* w) {
  while (w->b < w->end) {
    prefetch_record_ahead(w->tris, w->bins, w->b, w->end);
    w->ti = w->bins[w->b++];
    w->t = w->tris + w->ti;
    if (tile_cover_at(w->t, w->tx0, w->ty0, &w->c, w->all_samples, w->sx, w->sy)) {
      w->zcol = depth_columns_at(w->t, w->tx0, (float)w->sx / 16.0f);
      return 1;
    }
  }
  return 0;
}

/* A triangle's colour where it is shaded alike at every pixel (an unlit, untextured material, and
 * not a mirror that reflects in this view): `flat` and the premultiplied colour (shade_row's values, times
 * alpha). Looked up once per triangle and tile, not per row. */
typedef struct {
  int flat;
  int reflects; /* a mirror whose reflection this view renders: shaded per row (mirror_row) */
  float4 c;
} FlatColour;

inline FlatColour flat_colour(__global const StSetupTri* t, const ShadeInputs* in) {
  StMaterial mt = in->materials[in->key_material[key_id_of(t)]];
  uint mirror = in->key_mirror[key_id_of(t)];
  FlatColour f;
  f.reflects = mirror != ST_NONE && in->mirror_weight[mirror] > 0.0f;
  f.flat = mt.model != ST_MODEL_PHONG && mt.texture == ST_NONE && !f.reflects;
  f.c = (float4)(mt.r * mt.a, mt.g * mt.a, mt.b * mt.a, mt.a);
  return f;
}

/* A triangle's covered pixels in the tile, packed and shaded ST_ROW_W at a time
 * (premultiplied), then handed out row by row: a triangle shaded per pixel whose rows leave
 * lanes empty (a few pixels a row over several rows, or the edge of a larger one) costs a lane
 * per pixel, not 16 (or 8) a row. Each row's covered centres are one run of lanes (the triangle
 * is convex), packed in row order: row j's lane i has its colour at from[j] + i. Lanes around
 * the runs hold other finite colours (a neighbour's, or 0 before the first and after the last),
 * never used: every caller selects the covered lanes. Each lane gets shade_row's bits. */
#define ST_PACK_LEAD ST_TILE /* the zeros before the first packed pixel (a run loads from 15 before) */
#define ST_PACK_SIZE (ST_PACK_LEAD + ST_TILE * ST_TILE + ST_TILE)
typedef struct {
  float r[ST_PACK_SIZE], g[ST_PACK_SIZE], b[ST_PACK_SIZE], a[ST_PACK_SIZE];
  int from[ST_TILE];
} PackedShade;

/* Row j's covered lanes b (bits) packed at pos + k: the lanes from the first to the last (at the
 * centres that is every covered lane and no other, the triangle being convex), each as
 * j << 4 | column, with one unaligned 16-byte store (vstore16 of a private uchar16 is sixteen
 * byte stores; pos needs 16 bytes past the last pixel). Returns the run's first lane; *run is its
 * length (0 for no lane). */
inline uint pack_run(uchar* pos, uint k, uint j, uint b, uint* run) {
  const uint c0 = b ? (uint)__builtin_ctz(b) : 0u;
  *run = b ? 32u - (uint)__builtin_clz(b) - c0 : 0u;
  const uchar16 at = (uchar16)(uchar)(j << 4 | c0) + LANES_UCHAR16;
  __builtin_memcpy(pos + k, &at, sizeof at);
  return c0;
}

/* Triangle t's `count` packed pixels (pack_run's positions from pos) shaded ST_ROW_W at a time
 * and stored premultiplied from r, g, b, a on: each lane gets shade_row's bits for its pixel. A
 * last partial group's spare lanes shade the first pixel and store up to ST_ROW_W − 1 past the
 * last. The exact method's shade_ahead and the row methods' pack_and_shade. */
inline void shade_packed(__global const StSetupTri* t, const uchar* pos, int count, int tx0, int ty0,
                         const ShadeInputs* in, float* r, float* g, float* b, float* a) {
  const XI first = (XI)(int)pos[0];
  for (int c = 0; c < count; c += ST_ROW_W) {
    const XI p = select(first, X_CONV_INT(X_VLOAD(0, pos + c)), XLANES < count - c);
    const XF px = X_CONV_FLOAT((XI)tx0 + (p & 15)) + 0.5f;
    const XF py = X_CONV_FLOAT((XI)ty0 + (p >> 4)) + 0.5f;
    X_(Rgba) s = X_(shade_points)(t, px, py, in);
    X_VSTORE(s.r * s.a, 0, r + c);
    X_VSTORE(s.g * s.a, 0, g + c);
    X_VSTORE(s.b * s.a, 0, b + c);
    X_VSTORE(s.a, 0, a + c);
  }
}

/* Zeros in the ST_PACK_LEAD colours before the first packed pixel and the ST_TILE after the
 * `count` packed ones, so that every lane a row or segment loads around its run is finite. */
inline void zero_packed_ends(float* r, float* g, float* b, float* a, int count) {
  const float16 zero = (float16)0.0f;
  vstore16(zero, 0, r);
  vstore16(zero, 0, g);
  vstore16(zero, 0, b);
  vstore16(zero, 0, a);
  vstore16(zero, 0, r + ST_PACK_LEAD + count);
  vstore16(zero, 0, g + ST_PACK_LEAD + count);
  vstore16(zero, 0, b + ST_PACK_LEAD + count);
  vstore16(zero, 0, a + ST_PACK_LEAD + count);
}

/* Packs and shades the covered lanes of the triangle's rows (its cover cv, not advanced); 0 when
 * its rows fill the lanes the row path would shade (16 a row, or 8 for a row within one half:
 * then shade by rows). Out of line, and called only for triangles shaded per pixel: flat ones keep
 * the row loop as lean as without it. */
__attribute__((noinline)) int pack_and_shade(__global const StSetupTri* t, const TileCover* cv, int tx0, int ty0,
                                             const ShadeInputs* in, PackedShade* ps) {
  uchar pos[ST_TILE * ST_TILE + ST_TILE]; /* row << 4 | column per packed pixel */
  int k = 0, row_lanes = 0;
  TileCover c = *cv;
  for (int j = cv->j0; j <= cv->j1; ++j) {
    const uint b = lane_bits16(cover_row(&c));
    uint run;
    ps->from[j] = ST_PACK_LEAD + k - (int)pack_run(pos, (uint)k, (uint)j, b, &run);
    k += (int)run;
    row_lanes += b == 0 ? 0 : ((b & 0xFFu) && (b >> 8)) ? 16 : 8; /* as shaded_row */
  }
  if (k == 0 || k >= row_lanes) return 0;
  shade_packed(t, pos, k, tx0, ty0, in, ps->r + ST_PACK_LEAD, ps->g + ST_PACK_LEAD, ps->b + ST_PACK_LEAD,
               ps->a + ST_PACK_LEAD);
  zero_packed_ends(ps->r, ps->g, ps->b, ps->a, k);
  return 1;
}

/* The alpha that shading gives a row's lanes (its material's, times its texture's texel, after its
 * alpha test; base_points): what a pass that needs no colour reads, without shading. Untextured,
 * the same value for every lane. */
inline float16 alpha_row(__global const StSetupTri* t, const StMaterial* mt, float16 px, float py,
                         const ShadeInputs* in) {
  if (mt->texture == ST_NONE)
    return (float16)(mt->alpha_cutoff >= 0.0f ? (mt->a >= mt->alpha_cutoff ? 1.0f : 0.0f) : mt->a);
  return base_points16(t, mt, px + in->params.shade_dx, (float16)(py + in->params.shade_dy), in).a; /* as shade_points */
}

/* Whether pack_and_shade may take the triangle. */
inline int packable(const FlatColour* fc) { return !fc->flat && !fc->reflects; }

/* Row j's colours from the packed lanes (pack_and_shade): its covered lanes'; the others finite. */
inline Rgba16 unpack_row(const PackedShade* ps, int j) {
  const int at = ps->from[j];
  Rgba16 c = {vload16(0, ps->r + at), vload16(0, ps->g + at), vload16(0, ps->b + at), vload16(0, ps->a + at)};
  return c;
}

/* The non-flat part of premultiplied_row.
 * lean as without it. */
inline Rgba16 shaded_row(__global const StSetupTri* t, int16 m, float16 px, float py,
                                            const ShadeInputs* in) {
  Rgba16 c;
  int lo = any_lane8(m.lo), hi = any_lane8(m.hi);
  if (lo != hi) { /* the covered lanes are in one half: shade it at 8 lanes, copy it to the other */
    Rgba8 h = shade_row8(t, lo ? px.lo : px.hi, py, in);
    c.r = (float16)(h.r * h.a, h.r * h.a);
    c.g = (float16)(h.g * h.a, h.g * h.a);
    c.b = (float16)(h.b * h.a, h.b * h.a);
    c.a = (float16)(h.a, h.a);
    return c;
  }
  c = shade_row16(t, px, py, in);
  c.r *= c.a;
  c.g *= c.a;
  c.b *= c.a;
  return c;
}

/* Shades every covered lane (m) of a row and premultiplies (one call per triangle row; a flat
 * colour is only broadcast). A row whose covered lanes are all in one half shades that half at 8
 * lanes (the same bits per lane): small triangles cover a few pixels of a row. Uncovered lanes
 * get finite values. */
inline Rgba16 premultiplied_row(__global const StSetupTri* t, const FlatColour* fc, int16 m, float16 px, float py,
                                const ShadeInputs* in) {
  if (!fc->flat) return shaded_row(t, m, px, py, in);
  Rgba16 c = {(float16)fc->c.x, (float16)fc->c.y, (float16)fc->c.z, (float16)fc->c.w};
  return c;
}

#endif
