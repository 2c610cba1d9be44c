/* strata — vertex transform and triangle setup (docs/rasterization.md §1–§5).
 *
 * setup_count: per source triangle, how many setup triangles it yields (0..7) and the counters,
 *              stored at the triangle's key id (its canonical rank, key_ids[prim]).
 * setup_emit:  the same work again, writing the triangles at the offsets scanned in key-id
 *              order, so the output is in key-id order and sized exactly (no per-triangle
 *              worst-case slots). Binning keeps that order, so every tile sees its triangles in
 *              key-id order: a strict depth comparison in arrival order is the key's order, and
 *              no per-tile loop depends on where a triangle sits in the scene's list. It also
 *              writes each one's binning work: the tiles its bounding box spans. */
#include "common.cl"

typedef struct {
  float4 c;  /* clip position */
  float u, v; /* source-triangle barycentric */
} ClipVert;

inline float4 transform_point(__constant const float* m, float x, float y, float z) {
  float4 c;
  c.x = ((m[0] * x + m[4] * y) + m[8] * z) + m[12];
  c.y = ((m[1] * x + m[5] * y) + m[9] * z) + m[13];
  c.z = ((m[2] * x + m[6] * y) + m[10] * z) + m[14];
  c.w = ((m[3] * x + m[7] * y) + m[11] * z) + m[15];
  return c;
}

inline float plane_distance(int p, float4 c, float gx, float gy, float4 user) {
  switch (p) {
    case 0: return c.z + c.w;
    case 1: return c.w - c.z;
    case 2: return c.x + gx * c.w;
    case 3: return gx * c.w - c.x;
    case 4: return c.y + gy * c.w;
    case 5: return gy * c.w - c.y;
    default: return ((user.x * c.x + user.y * c.y) + user.z * c.z) + user.w * c.w; /* a mirror's plane */
  }
}

inline ClipVert clip_lerp(ClipVert a, ClipVert b, float t) {
  ClipVert r;
  r.c = a.c + t * (b.c - a.c);
  r.u = a.u + t * (b.u - a.u);
  r.v = a.v + t * (b.v - a.v);
  return r;
}

/* Sutherland–Hodgman against the six planes (and a mirror's plane as a seventh); returns the
 * polygon's vertex count (0 if culled). */
inline int clip_polygon(ClipVert* poly, float gx, float gy, float4 user, int planes, int* needed_clip) {
  ClipVert tmp[ST_MAX_CLIP_VERTICES];
  int n = 3;
  *needed_clip = 0;
  for (int p = 0; p < planes; ++p) {
    float d[ST_MAX_CLIP_VERTICES];
    int outside = 0;
    for (int i = 0; i < n; ++i) {
      d[i] = plane_distance(p, poly[i].c, gx, gy, user);
      outside += d[i] < 0.0f;
    }
    if (outside == 0) continue;
    *needed_clip = 1;
    if (outside == n) return 0;
    int m = 0;
    for (int i = 0; i < n; ++i) {
      int j = (i + 1 == n) ? 0 : i + 1;
      /* a convex polygon gains at most one vertex per plane (9 after six planes); rounding
       * could in principle break convexity, so the capacity is enforced, never overrun */
      if (d[i] >= 0.0f && m < ST_MAX_CLIP_VERTICES) tmp[m++] = poly[i];
      /* interpolate from the inside end, so an edge two triangles share (walked in opposite
       * directions) gets the same point in both: no crack along a clipped shared edge */
      if (m == ST_MAX_CLIP_VERTICES) continue;
      if (d[i] >= 0.0f && d[j] < 0.0f) tmp[m++] = clip_lerp(poly[i], poly[j], d[i] / (d[i] - d[j]));
      if (d[i] < 0.0f && d[j] >= 0.0f) tmp[m++] = clip_lerp(poly[j], poly[i], d[j] / (d[j] - d[i]));
    }
    for (int i = 0; i < m; ++i) poly[i] = tmp[i];
    n = m;
  }
  return n;
}

typedef struct {
  int X, Y;          /* snapped, 8 sub-pixel bits */
  float z, iw, uw, vw;
} ScreenVert;

/* The snapped position alone (what the count pass needs), then the rest of the vertex. */
inline void project_xy(ClipVert a, float half_w, float half_h, ScreenVert* s) {
  float x_px = (a.c.x / a.c.w + 1.0f) * half_w;
  float y_px = (1.0f - a.c.y / a.c.w) * half_h;
  s->X = (int)rint(x_px * 256.0f);
  s->Y = (int)rint(y_px * 256.0f);
}

inline void project_rest(ClipVert a, ScreenVert* s) {
  s->z = (a.c.z / a.c.w) * 0.5f + 0.5f;
  s->iw = 1.0f / a.c.w;
  s->uw = a.u / a.c.w;
  s->vw = a.v / a.c.w;
}

/* Plane of values f0, f1, f2 over the snapped vertices, relative to vertex 0 (§5). */
inline float3 plane_of(float f0, float f1, float f2, float x10, float y10, float x20, float y20,
                       float D) {
  float fx = ((f1 - f0) * y20 - (f2 - f0) * y10) / D;
  float fy = ((f2 - f0) * x10 - (f1 - f0) * x20) / D;
  return (float3)(f0, fx, fy);
}

/* Whether a snapped triangle is set up at all: not degenerate (*degenerate = 1 if it is), with a
 * pixel centre in its bounding box (bbox: x0, y0, x1, y1). Back-facing triangles (area2 > 0)
 * get vertices 1 and 2 swapped so every triangle has area2 < 0; *flags says so. */
inline int triangle_accepted(ScreenVert* v0, ScreenVert* v1, ScreenVert* v2, int width, int height,
                             uint flip_winding, long* area2_out, int* bbox, uint* flags, int* degenerate) {
  *degenerate = 0;
  long area2 = (long)(v1->X - v0->X) * (long)(v2->Y - v0->Y) - (long)(v2->X - v0->X) * (long)(v1->Y - v0->Y);
  if (area2 == 0) {
    *degenerate = 1;
    return 0;
  }
  *flags = 0;
  if (area2 > 0) {
    ScreenVert s = *v1;
    *v1 = *v2;
    *v2 = s;
    area2 = -area2;
    *flags |= ST_FLAG_BACK_FACING;
  }
  if (flip_winding) *flags ^= ST_FLAG_BACK_FACING; /* a mirrored view sees the other side */
  int minX = min(v0->X, min(v1->X, v2->X)), maxX = max(v0->X, max(v1->X, v2->X));
  int minY = min(v0->Y, min(v1->Y, v2->Y)), maxY = max(v0->Y, max(v1->Y, v2->Y));
  /* pixel i is a candidate iff its centre 256 i + 128 lies in [minX, maxX] */
  bbox[0] = max((int)floor_div_l((long)minX - 128 + 255, 256), 0);
  bbox[2] = min((int)floor_div_l((long)maxX - 128, 256), width - 1);
  bbox[1] = max((int)floor_div_l((long)minY - 128 + 255, 256), 0);
  bbox[3] = min((int)floor_div_l((long)maxY - 128, 256), height - 1);
  *area2_out = area2;
  return bbox[0] <= bbox[2] && bbox[1] <= bbox[3];
}

/* Builds the setup record of one snapped triangle; returns 0 (degenerate or no pixel centre),
 * 1 (accepted). */
inline int setup_triangle(ScreenVert v0, ScreenVert v1, ScreenVert v2, uint prim, uint key_id, int width,
                          int height, uint flip_winding, StSetupTri* t, int* degenerate) {
  long area2;
  int bbox[4];
  uint flags;
  if (!triangle_accepted(&v0, &v1, &v2, width, height, flip_winding, &area2, bbox, &flags, degenerate)) return 0;
  int bx0 = bbox[0], by0 = bbox[1], bx1 = bbox[2], by1 = bbox[3];

  int X[3] = {v0.X, v1.X, v2.X};
  int Y[3] = {v0.Y, v1.Y, v2.Y};
  for (int e = 0; e < 3; ++e) {
    int i = e, j = (e + 1) % 3;
    long dx = (long)X[j] - X[i], dy = (long)Y[j] - Y[i];
    long bias = (dy > 0 || (dy == 0 && dx < 0)) ? 0 : 1; /* top-left rule */
    long c = dy * (128 - (long)X[i]) - dx * (128 - (long)Y[i]);
    t->A[e] = (int)dy;
    t->B[e] = (int)(-dx);
    t->K[e] = floor_div_l(c - bias, 256);
  }
  t->bbox[0] = bx0;
  t->bbox[1] = by0;
  t->bbox[2] = bx1;
  t->bbox[3] = by1;

  float x0 = (float)v0.X / 256.0f, y0 = (float)v0.Y / 256.0f;
  float x10 = (float)v1.X / 256.0f - x0, y10 = (float)v1.Y / 256.0f - y0;
  float x20 = (float)v2.X / 256.0f - x0, y20 = (float)v2.Y / 256.0f - y0;
  float D = (float)area2 * (1.0f / 65536.0f); /* exact area: float products cancel on slivers */
  float3 pz = plane_of(v0.z, v1.z, v2.z, x10, y10, x20, y20, D);
  float3 pw = plane_of(v0.iw, v1.iw, v2.iw, x10, y10, x20, y20, D);
  float3 pu = plane_of(v0.uw, v1.uw, v2.uw, x10, y10, x20, y20, D);
  float3 pv = plane_of(v0.vw, v1.vw, v2.vw, x10, y10, x20, y20, D);
  t->ox = x0;
  t->oy = y0;
  t->z0 = pz.x; t->zx = pz.y; t->zy = pz.z;
  t->w0 = pw.x; t->wx = pw.y; t->wy = pw.z;
  t->u0 = pu.x; t->ux = pu.y; t->uy = pu.z;
  t->v0 = pv.x; t->vx = pv.y; t->vy = pv.z;
  t->prim = prim;
  t->id_flags = key_id << ST_FLAG_BITS | flags;
  return 1;
}

/* Clips and sets up source triangle `prim` (key id `key_id`); writes up to 7 records to out
 * (when out != 0) and returns how many were accepted. Counters go to stats (when stats != 0). */
inline int setup_source_triangle(__global const float* positions, __constant const float* mvp,
                                 uint prim, uint key_id, int width, int height, StSetupParams sp,
                                 __global StSetupTri* out, __global uint* work, volatile __global uint* stats,
                                 uint* flags) {
  __global const float* p = positions + 9 * (size_t)prim;
  *flags = 0;
  if (prim - sp.skip_first < sp.skip_count) return 0;
  if (sp.keep_count && prim - sp.keep_first >= sp.keep_count) return 0;
  ClipVert poly[ST_MAX_CLIP_VERTICES];
  for (int k = 0; k < 3; ++k) {
    poly[k].c = transform_point(mvp, p[3 * k], p[3 * k + 1], p[3 * k + 2]);
    poly[k].u = (k == 1) ? 1.0f : 0.0f;
    poly[k].v = (k == 2) ? 1.0f : 0.0f;
  }
  int finite = 1;
  for (int k = 0; k < 3; ++k) finite &= all(isfinite(poly[k].c));
  if (!finite) {
    if (stats) atomic_inc(&stats[ST_STAT_NAN]);
    return 0;
  }
  float gx = 2.0f * ST_GUARD_BAND_PX / (float)width;
  float gy = 2.0f * ST_GUARD_BAND_PX / (float)height;
  int needed_clip;
  float4 user = (float4)(sp.clip_x, sp.clip_y, sp.clip_z, sp.clip_w);
  int n = clip_polygon(poly, gx, gy, user, sp.user_clip ? 7 : 6, &needed_clip);
  if (stats && needed_clip) atomic_inc(&stats[n == 0 ? ST_STAT_CULLED : ST_STAT_CLIPPED]);
  if (n < 3) return 0;

  float half_w = 0.5f * (float)width, half_h = 0.5f * (float)height;
  ScreenVert s[ST_MAX_CLIP_VERTICES];
  for (int k = 0; k < n; ++k) {
    project_xy(poly[k], half_w, half_h, &s[k]);
    if (out) project_rest(poly[k], &s[k]);
  }
  int accepted = 0;
  for (int k = 1; k + 1 < n; ++k) {
    int degenerate;
    if (!out) { /* the count pass: acceptance only */
      ScreenVert a = s[0], b = s[k], c = s[k + 1];
      long area2;
      int bbox[4];
      uint f;
      if (triangle_accepted(&a, &b, &c, width, height, sp.flip_winding, &area2, bbox, &f, &degenerate)) {
        if (accepted == 0) *flags = f;
        ++accepted;
      } else if (degenerate && stats) {
        atomic_inc(&stats[ST_STAT_DEGENERATE]);
      }
      continue;
    }
    StSetupTri t;
    if (setup_triangle(s[0], s[k], s[k + 1], prim, key_id, width, height, sp.flip_winding, &t, &degenerate)) {
      out[accepted] = t;
      work[accepted] = (uint)(((t.bbox[2] >> ST_TILE_SHIFT) - (t.bbox[0] >> ST_TILE_SHIFT) + 1) *
                              ((t.bbox[3] >> ST_TILE_SHIFT) - (t.bbox[1] >> ST_TILE_SHIFT) + 1));
      if (accepted == 0) *flags = t.id_flags & ((1u << ST_FLAG_BITS) - 1u);
      ++accepted;
    } else if (degenerate && stats) {
      atomic_inc(&stats[ST_STAT_DEGENERATE]);
    }
  }
  return accepted;
}

/* counts[key] and key_flags[key], key = key_ids[prim]: the setup triangles the primitive yields
 * and the ST_FLAG_* of its first accepted one (its facing, for methods that order by face). */
__kernel void setup_count(__global const float* positions, uint triangles, __constant const float* mvp,
                          int width, int height, StSetupParams sp, __global const uint* key_ids,
                          __global uint* counts, volatile __global uint* stats, __global uint* key_flags) {
  uint prim = get_global_id(0);
  if (prim >= triangles) return;
  uint key = key_ids[prim], flags;
  counts[key] = (uint)setup_source_triangle(positions, mvp, prim, key, width, height, sp, 0, 0, stats, &flags);
  key_flags[key] = flags;
}

/* One work-item per key id (primitive_of_key[key]: its triangle), so the records are written in
 * order and only the vertices are read out of order. Each record's work is capped at work_cap
 * (the host's (2^32 − 1) / records), so that its 32-bit prefix cannot wrap. */
__kernel void setup_emit(__global const float* positions, uint triangles, __constant const float* mvp,
                         int width, int height, StSetupParams sp, __global const uint* primitive_of_key,
                         __global const uint* offsets, __global StSetupTri* out, __global uint* work,
                         uint work_cap) {
  uint key = get_global_id(0);
  if (key >= triangles) return;
  uint first = offsets[key], n = offsets[key + 1] - first;
  if (n == 0) return;
  uint prim = primitive_of_key[key], flags;
  setup_source_triangle(positions, mvp, prim, key, width, height, sp, out + first, work + first, 0, &flags);
  for (uint k = first; k < first + n; ++k) work[k] = min(work[k], work_cap);
}
