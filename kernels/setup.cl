/* strata — vertex transform and triangle setup (docs/rasterization.md §1–§5).
 *
 * setup_count: per source triangle, how many setup triangles it yields (0..7) and the counters,
 *              stored at the triangle's key id (its canonical rank).
 * setup_emit:  the same work again, writing the triangles at the offsets scanned in key-id
 *              order, so the output is in key-id order and sized exactly (no per-triangle
 *              worst-case slots). Binning keeps that order, so every tile sees its triangles in
 *              key-id order: a strict depth comparison in arrival order is the key's order, and
 *              no per-tile loop depends on where a triangle sits in the scene's list. It also
 *              writes each one's binning work: the tiles its bounding box spans.
 *
 * Both work on blocks of ST_ROW_W key ids, one triangle per vector lane (lanes.cl): transform,
 * the clip test, snapping, orientation, the bounding box and the record are vector arithmetic.
 * A triangle that crosses a clip plane (or has a vertex at w = 0) leaves its lane for the scalar
 * clipper below, out of line: few triangles need it, and its arrays stay off the block's frame.
 * The two paths do the same float operations, so a triangle's record has the same bits on
 * either. Recomputing the transform in setup_emit costs less than storing and reloading the
 * snapped vertices would (they are 48 bytes a triangle; the positions are 36). */
#include "lanes.cl"

typedef struct {
  float4 c;  /* clip position */
  float u, v; /* source-triangle barycentric */
} ClipVert;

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
                             uint flip_winding, int margin, long* area2_out, int* bbox, uint* flags,
                             int* degenerate) {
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
  /* pixel i is a candidate iff its centre 256 i + 128 lies in [minX − margin, maxX + margin]
   * (StSetupParams::sample_margin) */
  bbox[0] = max((int)floor_div_l((long)minX - 128 - margin + 255, 256), 0);
  bbox[2] = min((int)floor_div_l((long)maxX - 128 + margin, 256), width - 1);
  bbox[1] = max((int)floor_div_l((long)minY - 128 - margin + 255, 256), 0);
  bbox[3] = min((int)floor_div_l((long)maxY - 128 + margin, 256), height - 1);
  *area2_out = area2;
  return bbox[0] <= bbox[2] && bbox[1] <= bbox[3];
}

/* Builds the setup record of one snapped triangle; returns 0 (degenerate or no pixel centre),
 * 1 (accepted). */
inline int setup_triangle(ScreenVert v0, ScreenVert v1, ScreenVert v2, uint prim, uint key_id, int width,
                          int height, uint flip_winding, int margin, StSetupTri* t, int* degenerate) {
  long area2;
  int bbox[4];
  uint flags;
  if (!triangle_accepted(&v0, &v1, &v2, width, height, flip_winding, margin, &area2, bbox, &flags, degenerate))
    return 0;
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

/* Clips and sets up source triangle `prim` (key id `key_id`) from its vertices' clip-space
 * positions (setup_block's); writes up to 7 records to out (when out != 0) and returns how many
 * were accepted. Counters go to stats (when stats != 0). The scalar path: the blocks below send
 * it only the triangles that need clipping. */
__attribute__((noinline)) int setup_source_triangle(const float4* clip, uint prim, uint key_id, int width, int height,
                                                    StSetupParams sp, __global StSetupTri* out, __global uint* work,
                                                    volatile __global uint* stats, uint* flags) {
  *flags = 0;
  ClipVert poly[ST_MAX_CLIP_VERTICES];
  for (int k = 0; k < 3; ++k) {
    poly[k].c = clip[k];
    poly[k].u = (k == 1) ? 1.0f : 0.0f;
    poly[k].v = (k == 2) ? 1.0f : 0.0f;
  }
  /* finite: the block counts the others as nan */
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
      if (triangle_accepted(&a, &b, &c, width, height, sp.flip_winding, sp.sample_margin, &area2, bbox, &f, &degenerate)) {
        if (accepted == 0) *flags = f;
        ++accepted;
      } else if (degenerate && stats) {
        atomic_inc(&stats[ST_STAT_DEGENERATE]);
      }
      continue;
    }
    StSetupTri t;
    if (setup_triangle(s[0], s[k], s[k + 1], prim, key_id, width, height, sp.flip_winding, sp.sample_margin, &t, &degenerate)) {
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

/* A block of ST_ROW_W triangles after transform, snapping and orientation, one per lane. Lanes
 * are -1 (true) or 0 in the masks. */
typedef struct {
  XI X[3], Y[3];          /* snapped, 8 sub-pixel bits; oriented so that area2 < 0 */
  XF z[3], iw[3], uw[3], vw[3];
  XD area2;               /* exact (products of 24-bit integers) */
  XI flags;               /* ST_FLAG_* */
  XI bx0, by0, bx1, by1;  /* inclusive pixels, clamped to the image */
  XI accepted;            /* one setup triangle from the vector path */
  XI slow;                /* the lane needs the clipper: setup_source_triangle */
  XI nan, degenerate;     /* for the counters */
  XF cx[3], cy[3], cz[3], cw[3]; /* clip-space positions, for the clipper */
} SetupBlock;

/* Clip-space position of one vertex of each lane. */
typedef struct {
  XF x, y, z, w;
} XClip;

inline XClip x_transform(__constant const float* m, XF x, XF y, XF z) {
  XClip c;
  c.x = ((m[0] * x + m[4] * y) + m[8] * z) + m[12];
  c.y = ((m[1] * x + m[5] * y) + m[9] * z) + m[13];
  c.z = ((m[2] * x + m[6] * y) + m[10] * z) + m[14];
  c.w = ((m[3] * x + m[7] * y) + m[11] * z) + m[15];
  return c;
}

/* Lanes where the vertex is outside one of the planes clip_polygon tests (plane_distance's
 * arithmetic), or at w <= 0 (where projecting would divide by zero: the scalar path decides). */
inline XI x_outside(XClip c, float gx, float gy, float4 user, uint user_clip) {
  XI out = isless(c.z + c.w, 0.0f) | isless(c.w - c.z, 0.0f) | isless(c.x + gx * c.w, 0.0f) |
           isless(gx * c.w - c.x, 0.0f) | isless(c.y + gy * c.w, 0.0f) | isless(gy * c.w - c.y, 0.0f) |
           islessequal(c.w, 0.0f);
  if (user_clip) out |= isless(((user.x * c.x + user.y * c.y) + user.z * c.z) + user.w * c.w, 0.0f);
  return out;
}

inline XI x_finite(XClip c) { return isfinite(c.x) & isfinite(c.y) & isfinite(c.z) & isfinite(c.w); }

/* Swaps vertices 1 and 2 where m is set. */
inline void swap12_i(XI* v, XI m) {
  XI t = v[1];
  v[1] = select(v[1], v[2], m);
  v[2] = select(v[2], t, m);
}
inline void swap12_f(XF* v, XI m) {
  XF t = v[1];
  v[1] = select(v[1], v[2], m);
  v[2] = select(v[2], t, m);
}

/* Lanes whose triangle covers a pixel centre, unless it is small (then the raster decides): a
 * small triangle between pixel centres yields no record at all, so a mesh of sub-pixel triangles
 * writes and bins only those that make fragments. Small: a box of at most 2×2 pixels, clamped to
 * the image (its corners are then all the candidate pixels), and vertices less than 4 pixels
 * apart on each axis (a huge triangle whose corner just reaches into the image also has a 2×2
 * box). The edge function at pixel (i, j) in sub-pixel units,
 * F = dy·(256 i + 128 − Xa) − dx·(256 j + 128 − Ya), covers iff F − bias ≥ 0 (the raster's test:
 * setup_triangle's K is ⌊(F(0, 0) − bias) / 256⌋); for a small triangle every factor is below
 * 2^10, so F is exact in 32 bits (other lanes are zeroed first and ignored). */
inline XI covers_a_centre(const SetupBlock* b) {
  XI span_x = max(b->X[0], max(b->X[1], b->X[2])) - min(b->X[0], min(b->X[1], b->X[2]));
  XI span_y = max(b->Y[0], max(b->Y[1], b->Y[2])) - min(b->Y[0], min(b->Y[1], b->Y[2]));
  XI small = (b->bx1 - b->bx0 <= 1) & (b->by1 - b->by0 <= 1) & (span_x < 1024) & (span_y < 1024), hit = (XI)0;
  XI dx[3], dy[3], bias[3];
  for (int e = 0; e < 3; ++e) {
    int j = (e + 1) % 3;
    dx[e] = select((XI)0, b->X[j] - b->X[e], small);
    dy[e] = select((XI)0, b->Y[j] - b->Y[e], small);
    bias[e] = ((dy[e] > 0) | ((dy[e] == 0) & (dx[e] < 0))) + 1;
  }
  for (int k = 0; k < 4; ++k) {
    XI cx = (((k & 1) ? b->bx1 : b->bx0) << 8) + 128, cy = (((k & 2) ? b->by1 : b->by0) << 8) + 128;
    XI in = (XI)-1;
    for (int e = 0; e < 3; ++e) {
      XI ox = select((XI)0, cx - b->X[e], small), oy = select((XI)0, cy - b->Y[e], small);
      in &= dy[e] * ox - dx[e] * oy - bias[e] >= 0;
    }
    hit |= in;
  }
  return ~small | hit;
}

/* The lanes' source triangles (prims; valid lanes only) through project_xy, project_rest and
 * triangle_accepted, vector for vector. */
__attribute__((always_inline)) inline void setup_block(__global const float* positions, __constant const float* mvp,
                                                       XU prims, XI valid, int width, int height, StSetupParams sp,
                                                       SetupBlock* b) {
  uint at[ST_ROW_W]; /* each lane's triangle (lanes that are not valid read triangle 0) */
  X_VSTORE(select((XU)0u, prims, X_AS_UINT(valid)), 0, at);
  const float gx = 2.0f * ST_GUARD_BAND_PX / (float)width, gy = 2.0f * ST_GUARD_BAND_PX / (float)height;
  const float4 user = (float4)(sp.clip_x, sp.clip_y, sp.clip_z, sp.clip_w);
  const float half_w = 0.5f * (float)width, half_h = 0.5f * (float)height;
  XI finite = valid, outside = (XI)0;
  for (int k = 0; k < 3; ++k) {
    __global const float* p = positions + 3 * k;
    XClip c = x_transform(mvp, x_gather(p, at), x_gather(p + 1, at), x_gather(p + 2, at));
    b->cx[k] = c.x;
    b->cy[k] = c.y;
    b->cz[k] = c.z;
    b->cw[k] = c.w;
    finite &= x_finite(c);
    outside |= x_outside(c, gx, gy, user, sp.user_clip);
    /* clamped to ±2^20 pixels, NaN to a bound, so that no lane converts a value beyond int (the
     * lanes inside the guard band are within ±24576 and keep their bits; the others are not
     * accepted) */
    XF x_px = clamp((c.x / c.w + 1.0f) * half_w, -1048576.0f, 1048576.0f);
    XF y_px = clamp((1.0f - c.y / c.w) * half_h, -1048576.0f, 1048576.0f);
    b->X[k] = X_CONV_INT(rint(x_px * 256.0f));
    b->Y[k] = X_CONV_INT(rint(y_px * 256.0f));
    b->z[k] = (c.z / c.w) * 0.5f + 0.5f;
    b->iw[k] = 1.0f / c.w;
  }
  /* u/w, v/w of the barycentrics (0,0), (1,0), (0,1): 0/w is +0 for w > 0, 1/w is iw */
  b->uw[0] = b->uw[2] = b->vw[0] = b->vw[1] = (XF)0.0f;
  b->uw[1] = b->iw[1];
  b->vw[2] = b->iw[2];
  b->nan = valid & ~finite;
  b->slow = finite & outside;
  XI fast = finite & ~outside;
  XD a2 = X_CONV_DOUBLE(b->X[1] - b->X[0]) * X_CONV_DOUBLE(b->Y[2] - b->Y[0]) -
          X_CONV_DOUBLE(b->X[2] - b->X[0]) * X_CONV_DOUBLE(b->Y[1] - b->Y[0]);
  XI zero = X_CONV_INT(a2 == 0.0), back = X_CONV_INT(a2 > 0.0); /* long masks, as int masks */
  b->degenerate = fast & zero;
  swap12_i(b->X, back);
  swap12_i(b->Y, back);
  swap12_f(b->z, back);
  swap12_f(b->iw, back);
  swap12_f(b->uw, back);
  swap12_f(b->vw, back);
  b->area2 = select(a2, -a2, a2 > 0.0);
  b->flags = (back & (XI)ST_FLAG_BACK_FACING) ^ (XI)(sp.flip_winding ? ST_FLAG_BACK_FACING : 0u);
  XI minX = min(b->X[0], min(b->X[1], b->X[2])), maxX = max(b->X[0], max(b->X[1], b->X[2]));
  XI minY = min(b->Y[0], min(b->Y[1], b->Y[2])), maxY = max(b->Y[0], max(b->Y[1], b->Y[2]));
  /* pixel i is a candidate iff its centre 256 i + 128 lies in [minX − m, maxX + m], m the
   * multisample margin; >> 8 floors */
  const int m = sp.sample_margin;
  b->bx0 = max((minX - 128 - m + 255) >> 8, 0);
  b->bx1 = min((maxX - 128 + m) >> 8, width - 1);
  b->by0 = max((minY - 128 - m + 255) >> 8, 0);
  b->by1 = min((maxY - 128 + m) >> 8, height - 1);
  /* with a margin the samples, not the centres, decide: the raster tests them */
  b->accepted = fast & ~zero & (b->bx0 <= b->bx1) & (b->by0 <= b->by1) & (m > 0 ? (XI)-1 : covers_a_centre(b));
}

/* Lane i of a block through the clipper (setup_source_triangle). */
inline int lane_clipped(const SetupBlock* b, int i, uint prim, uint key_id, int width, int height, StSetupParams sp,
                        __global StSetupTri* out, __global uint* work, volatile __global uint* stats, uint* flags) {
  float4 clip[3];
  for (int k = 0; k < 3; ++k)
    clip[k] = (float4)(X_LANE_F(b->cx[k], i), X_LANE_F(b->cy[k], i), X_LANE_F(b->cz[k], i), X_LANE_F(b->cw[k], i));
  return setup_source_triangle(clip, prim, key_id, width, height, sp, out, work, stats, flags);
}

/* The block of key ids key0 … key0 + ST_ROW_W − 1 (primitives, when primitive_of_key is 0): their
 * primitives (*prims) and the lanes that are triangles of the pass (below `triangles`, not left
 * out by sp). */
inline XI block_prims(uint key0, uint triangles, __global const uint* primitive_of_key, StSetupParams sp,
                      XU* prims) {
  uint p[ST_ROW_W];
  int v[ST_ROW_W];
  for (int i = 0; i < ST_ROW_W; ++i) {
    uint key = key0 + (uint)i;
    uint prim = key >= triangles ? 0u : primitive_of_key ? primitive_of_key[key] : key;
    int kept = !(prim - sp.skip_first < sp.skip_count) && !(sp.keep_count && prim - sp.keep_first >= sp.keep_count);
    p[i] = prim;
    v[i] = key < triangles && kept ? -1 : 0;
  }
  *prims = X_VLOAD(0, p);
  return X_VLOAD(0, v);
}

/* counts[key] and key_flags[key], key = key_ids[prim], for a block of primitives (their positions
 * are contiguous): the setup triangles each one yields and the ST_FLAG_* of its first accepted
 * one (its facing, for methods that order by face). */
__kernel void setup_count(__global const float* positions, uint triangles, __constant const float* mvp,
                          int width, int height, StSetupParams sp, __global const uint* key_ids,
                          __global uint* counts, volatile __global uint* stats, __global uint* key_flags) {
  uint prim0 = get_global_id(0) * ST_ROW_W;
  if (prim0 >= triangles) return;
  XU prims;
  XI valid = block_prims(prim0, triangles, 0, sp, &prims);
  SetupBlock b;
  setup_block(positions, mvp, prims, valid, width, height, sp, &b);
  uint n[ST_ROW_W], f[ST_ROW_W];
  X_VSTORE(X_AS_UINT(b.accepted & 1), 0, n);
  X_VSTORE(X_AS_UINT(b.accepted & b.flags), 0, f);
  uint nan = 0, degenerate = 0;
  for (int i = 0; i < ST_ROW_W && prim0 + (uint)i < triangles; ++i) {
    uint prim = prim0 + (uint)i, key = key_ids[prim];
    if (X_LANE_I(b.slow, i)) n[i] = (uint)lane_clipped(&b, i, prim, key, width, height, sp, 0, 0, stats, &f[i]);
    counts[key] = n[i];
    key_flags[key] = f[i];
    nan += X_LANE_I(b.nan, i) & 1;
    degenerate += X_LANE_I(b.degenerate, i) & 1;
  }
  if (nan) atomic_add(&stats[ST_STAT_NAN], nan);
  if (degenerate) atomic_add(&stats[ST_STAT_DEGENERATE], degenerate);
}

/* The setup records of a block's vector lanes: setup_triangle's arithmetic, vector for vector.
 * The edge constants are exact in double (products of 24-bit integers, and floor of a division
 * by 256). */
typedef struct {
  XD K[3];
  XI A[3], B[3];
  XF ox, oy, pz[3], pw[3], pu[3], pv[3]; /* plane origin; planes as (value, d/dx, d/dy) */
  XI work;                               /* the tiles the bounding box spans */
} XRecord;

inline void x_plane(XF* out, const XF* f, XF x10, XF y10, XF x20, XF y20, XF D) {
  out[0] = f[0];
  out[1] = ((f[1] - f[0]) * y20 - (f[2] - f[0]) * y10) / D;
  out[2] = ((f[2] - f[0]) * x10 - (f[1] - f[0]) * x20) / D;
}

__attribute__((always_inline)) inline void x_record(const SetupBlock* b, XRecord* r) {
  for (int e = 0; e < 3; ++e) {
    int i = e, j = (e + 1) % 3;
    XI dx = b->X[j] - b->X[i], dy = b->Y[j] - b->Y[i];
    XI bias = ((dy > 0) | ((dy == 0) & (dx < 0))) + 1; /* top-left rule: 0 on top and left edges */
    XD c = X_CONV_DOUBLE(dy) * X_CONV_DOUBLE(128 - b->X[i]) - X_CONV_DOUBLE(dx) * X_CONV_DOUBLE(128 - b->Y[i]);
    r->K[e] = floor((c - X_CONV_DOUBLE(bias)) * (1.0 / 256.0));
    r->A[e] = dy;
    r->B[e] = -dx;
  }
  XF x0 = X_CONV_FLOAT(b->X[0]) / 256.0f, y0 = X_CONV_FLOAT(b->Y[0]) / 256.0f;
  XF x10 = X_CONV_FLOAT(b->X[1]) / 256.0f - x0, y10 = X_CONV_FLOAT(b->Y[1]) / 256.0f - y0;
  XF x20 = X_CONV_FLOAT(b->X[2]) / 256.0f - x0, y20 = X_CONV_FLOAT(b->Y[2]) / 256.0f - y0;
  XF D = X_CONV_FLOAT(b->area2) * (1.0f / 65536.0f); /* exact area: float products cancel on slivers */
  r->ox = x0;
  r->oy = y0;
  x_plane(r->pz, b->z, x10, y10, x20, y20, D);
  x_plane(r->pw, b->iw, x10, y10, x20, y20, D);
  x_plane(r->pu, b->uw, x10, y10, x20, y20, D);
  x_plane(r->pv, b->vw, x10, y10, x20, y20, D);
  r->work = ((b->bx1 >> ST_TILE_SHIFT) - (b->bx0 >> ST_TILE_SHIFT) + 1) *
            ((b->by1 >> ST_TILE_SHIFT) - (b->by0 >> ST_TILE_SHIFT) + 1);
}

/* Lane i of a block as setup record *t (setup_triangle's fields), written field by field: a
 * record assembled in private memory and copied stalls on store forwarding. */
inline void lane_record(const SetupBlock* b, const XRecord* r, int i, uint prim, uint key_id, __global StSetupTri* t) {
  for (int e = 0; e < 3; ++e) {
    t->K[e] = (long)((const double*)&r->K[e])[i];
    t->A[e] = X_LANE_I(r->A[e], i);
    t->B[e] = X_LANE_I(r->B[e], i);
  }
  t->bbox[0] = X_LANE_I(b->bx0, i);
  t->bbox[1] = X_LANE_I(b->by0, i);
  t->bbox[2] = X_LANE_I(b->bx1, i);
  t->bbox[3] = X_LANE_I(b->by1, i);
  t->ox = X_LANE_F(r->ox, i);
  t->oy = X_LANE_F(r->oy, i);
  t->z0 = X_LANE_F(r->pz[0], i); t->zx = X_LANE_F(r->pz[1], i); t->zy = X_LANE_F(r->pz[2], i);
  t->w0 = X_LANE_F(r->pw[0], i); t->wx = X_LANE_F(r->pw[1], i); t->wy = X_LANE_F(r->pw[2], i);
  t->u0 = X_LANE_F(r->pu[0], i); t->ux = X_LANE_F(r->pu[1], i); t->uy = X_LANE_F(r->pu[2], i);
  t->v0 = X_LANE_F(r->pv[0], i); t->vx = X_LANE_F(r->pv[1], i); t->vy = X_LANE_F(r->pv[2], i);
  t->prim = prim;
  t->id_flags = key_id << ST_FLAG_BITS | (uint)X_LANE_I(b->flags, i);
}

/* record_key[r] for every record r: the key id whose first record r is, ST_NONE for the further
 * records of a clipped triangle (setup_emit writes those with the first). */
__kernel void setup_record_keys(__global const uint* offsets, uint triangles, __global uint* record_key) {
  uint key = get_global_id(0);
  if (key >= triangles) return;
  uint first = offsets[key], end = offsets[key + 1];
  for (uint r = first; r < end; ++r) record_key[r] = r == first ? key : ST_NONE;
}

/* A block of ST_ROW_W records, so the records are written in order, every lane one of them
 * (sub-pixel meshes leave many key ids without a record), and only the vertices are read out of
 * order. Each record's work is capped at work_cap (the host's (2^32 − 1) / records), so that its
 * 32-bit prefix cannot wrap. */
__kernel void setup_emit(__global const float* positions, uint records, __constant const float* mvp,
                         int width, int height, StSetupParams sp, __global const uint* record_key,
                         __global const uint* primitive_of_key, __global const uint* offsets,
                         __global StSetupTri* out, __global uint* work, uint work_cap) {
  uint r0 = get_global_id(0) * ST_ROW_W;
  if (r0 >= records) return;
  uint key[ST_ROW_W], p[ST_ROW_W];
  int v[ST_ROW_W];
  for (int i = 0; i < ST_ROW_W; ++i) {
    key[i] = r0 + (uint)i < records ? record_key[r0 + i] : ST_NONE;
    v[i] = key[i] != ST_NONE ? -1 : 0;
    p[i] = v[i] ? primitive_of_key[key[i]] : 0u;
  }
  XU prims = X_VLOAD(0, p);
  SetupBlock b;
  setup_block(positions, mvp, prims, X_VLOAD(0, v), width, height, sp, &b);
  XRecord rec;
  x_record(&b, &rec);
  for (int i = 0; i < ST_ROW_W; ++i) {
    if (!v[i]) continue;
    uint r = r0 + (uint)i;
    if (X_LANE_I(b.slow, i)) {
      uint first = offsets[key[i]], n = offsets[key[i] + 1] - first, flags;
      lane_clipped(&b, i, p[i], key[i], width, height, sp, out + first, work + first, 0, &flags);
      for (uint k = first; k < first + n; ++k) work[k] = min(work[k], work_cap);
      continue;
    }
    lane_record(&b, &rec, i, p[i], key[i], out + r);
    work[r] = min((uint)X_LANE_I(rec.work, i), work_cap);
  }
}
