/* strata — vertex transform and triangle setup (docs/rasterization.md §1–§5).
 *
 * setup_vertices: each distinct vertex of the scene (DeviceScene's vertex table) through the
 *              view once: transform, clip test, projection, snapping. A mesh's vertex is a corner
 *              of about six triangles, and the two passes below read the results.
 * setup_count: per key id (the triangle's canonical rank), how many setup triangles it yields
 *              (0..7) and the counters.
 * setup_emit:  the same triangle work again for the accepted ones, writing the triangles at the
 *              offsets scanned in key-id order, so the output is in key-id order and sized
 *              exactly (no per-triangle worst-case slots). Binning keeps that order, so every
 *              tile sees its triangles in key-id order: a strict depth comparison in arrival
 *              order is the key's order, and no per-tile loop depends on where a triangle sits in
 *              the scene's list. It also writes each one's binning work: the tiles its bounding
 *              box spans.
 *
 * All three work on blocks of ST_ROW_W vertices or triangles, one per vector lane (lanes.cl):
 * the orientation, the bounding box and the record are vector arithmetic. A triangle with a
 * vertex outside a clip plane (or at w = 0) leaves its lane for the scalar clipper below, out of
 * line: few triangles need it, and its arrays stay off the block's frame. The clipper transforms
 * the triangle's positions with the same float operations as setup_vertices, so a triangle's
 * record has the same bits on either path. */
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
  s->X = (int)ST_RINT(x_px * 256.0f);
  s->Y = (int)ST_RINT(y_px * 256.0f);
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

/* Builds the setup record of one snapped triangle and its barycentric planes; returns 0
 * (degenerate or no pixel centre), 1 (accepted). */
inline int setup_triangle(ScreenVert v0, ScreenVert v1, ScreenVert v2, uint prim, uint key_id, int width,
                          int height, uint flip_winding, int margin, StSetupTri* t, StTriPlanes* pl,
                          int* degenerate) {
  long area2;
  int bbox[4];
  uint flags;
  if (!triangle_accepted(&v0, &v1, &v2, width, height, flip_winding, margin, &area2, bbox, &flags, degenerate))
    return 0;
  int bx0 = bbox[0], by0 = bbox[1], bx1 = bbox[2], by1 = bbox[3];

  t->X[0] = v0.X;
  t->X[1] = v1.X;
  t->X[2] = v2.X;
  t->Y[0] = v0.Y;
  t->Y[1] = v1.Y;
  t->Y[2] = v2.Y;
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
  pl->w0 = pw.x; pl->wx = pw.y; pl->wy = pw.z;
  pl->u0 = pu.x; pl->ux = pu.y; pl->uy = pu.z;
  pl->v0 = pv.x; pl->vx = pv.y; pl->vy = pv.z;
  t->prim = prim;
  t->id_flags = key_id << ST_FLAG_BITS | flags;
  t->centres = 0; /* the walk tests them (a clipped triangle); then the edges' biases */
  for (int e = 0; e < 3; ++e) {
    const int f = e == 2 ? 0 : e + 1;
    const long dx = (long)t->X[f] - t->X[e], dy = (long)t->Y[f] - t->Y[e];
    t->centres |= (dy > 0 || (dy == 0 && dx < 0) ? 0u : 1u) << (ST_EDGE_BIAS_SHIFT + e); /* top-left rule */
  }
  return 1;
}

/* A record's tile span for binning (binning.cl): (tx0 | tx1 << 16, ty0 | ty1 << 16), the tiles
 * its bounding box spans (an image side is at most max_image_side = 8192 pixels: 512 tiles). */
inline uint2 tile_span_words(int bx0, int by0, int bx1, int by1) {
  return (uint2)((uint)(bx0 >> ST_TILE_SHIFT) | (uint)(bx1 >> ST_TILE_SHIFT) << 16,
                 (uint)(by0 >> ST_TILE_SHIFT) | (uint)(by1 >> ST_TILE_SHIFT) << 16);
}

/* Clips and sets up source triangle `prim` (key id `key_id`) from its vertices' clip-space
 * positions (prim_clipped's); writes up to 7 records to out, their planes to planes (when
 * planes != 0), their binning work and tile spans (when out != 0), and returns how many
 * were accepted. Counters go to stats (when stats != 0). The scalar path: the blocks below send
 * it only the triangles that need clipping. */
__attribute__((noinline)) int setup_source_triangle(const float4* clip, uint prim, uint key_id, int width, int height,
                                                    StSetupParams sp, __global StSetupTri* out,
                                                    __global StTriPlanes* planes, __global uint* work,
                                                    __global uint2* spans, volatile __global uint* stats,
                                                    uint* flags) {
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
    StTriPlanes pl;
    if (setup_triangle(s[0], s[k], s[k + 1], prim, key_id, width, height, sp.flip_winding, sp.sample_margin, &t, &pl,
                       &degenerate)) {
      out[accepted] = t;
      if (planes) planes[accepted] = pl;
      work[accepted] = (uint)(((t.bbox[2] >> ST_TILE_SHIFT) - (t.bbox[0] >> ST_TILE_SHIFT) + 1) *
                              ((t.bbox[3] >> ST_TILE_SHIFT) - (t.bbox[1] >> ST_TILE_SHIFT) + 1));
      spans[accepted] = tile_span_words(t.bbox[0], t.bbox[1], t.bbox[2], t.bbox[3]);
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
  XF area2;               /* twice the signed area, < 0 after the orientation (exact, rounded once) */
  XI flags;               /* ST_FLAG_* */
  XI bx0, by0, bx1, by1;  /* inclusive pixels, clamped to the image */
  XI centres;             /* StSetupTri::centres */
  XI accepted;            /* one setup triangle from the vector path */
  XI slow;                /* the lane needs the clipper: setup_source_triangle */
  XI nan, degenerate;     /* for the counters */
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

/* The scene's vertices (each distinct position once: DeviceScene's vertex table, x, y and z in
 * blocks of `stride` floats, stride a multiple of 16) through the view, ST_ROW_W vertices a
 * work-item, with vector loads: the transform, the clip test, the projection and the snapping
 * happen once per vertex, not once per triangle corner (a mesh's vertex is a corner of about six
 * triangles), and setup_count and setup_emit read the results, out[v] = (X, Y, z, iw):
 * - X, Y: the snapped position (ints, 8 sub-pixel bits);
 * - z: z/w mapped to [0, 1];
 * - iw: 1/w, which is > 0 (or +inf) for a vertex setup takes as it is, and carries the clip
 *   test otherwise: NaN for a vertex with a non-finite clip coordinate, −1 for one outside a clip
 *   plane or at w <= 0 (its triangles go to the clipper, which starts from the positions). */
__kernel void setup_vertices(__global const float* vertices, uint stride, __constant const float* mvp, int width,
                             int height, StSetupParams sp, __global float4* out) {
  uint v0 = get_global_id(0) * ST_ROW_W;
  if (v0 >= stride) return;
  const float gx = 2.0f * ST_GUARD_BAND_PX / (float)width, gy = 2.0f * ST_GUARD_BAND_PX / (float)height;
  const float4 user = (float4)(sp.clip_x, sp.clip_y, sp.clip_z, sp.clip_w);
  const float half_w = 0.5f * (float)width, half_h = 0.5f * (float)height;
  XClip c = x_transform(mvp, X_VLOAD(0, vertices + v0), X_VLOAD(0, vertices + stride + v0),
                        X_VLOAD(0, vertices + 2 * stride + v0));
  /* clamped to ±2^20 pixels, NaN to a bound, so that no lane converts a value beyond int (the
   * vertices inside the guard band are within ±24576 and keep their bits; triangles with one
   * outside go to the clipper) */
  XF x_px = clamp((c.x / c.w + 1.0f) * half_w, -1048576.0f, 1048576.0f);
  XF y_px = clamp((1.0f - c.y / c.w) * half_h, -1048576.0f, 1048576.0f);
  XF X = X_AS_FLOAT(X_CONV_INT(ST_RINT(x_px * 256.0f))), Y = X_AS_FLOAT(X_CONV_INT(ST_RINT(y_px * 256.0f)));
  XF z = (c.z / c.w) * 0.5f + 0.5f;
  XF iw = select(1.0f / c.w, (XF)-1.0f, x_outside(c, gx, gy, user, sp.user_clip));
  iw = select(iw, (XF)NAN, ~x_finite(c));
  for (int i = 0; i < ST_ROW_W; ++i)
    out[v0 + i] = (float4)(X_LANE_F(X, i), X_LANE_F(Y, i), X_LANE_F(z, i), X_LANE_F(iw, i));
}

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

/* Edge e of a block's lanes: from vertex e to vertex e + 1, and its top-left bias (the edge
 * function's constant is ⌊(dy·(128 − X_e) − dx·(128 − Y_e) − bias) / 256⌋: x_record, x_touch,
 * covers_a_centre). */
inline void x_edge(const SetupBlock* b, int e, XI* dx, XI* dy, XI* bias) {
  const int j = (e + 1) % 3;
  *dx = b->X[j] - b->X[e];
  *dy = b->Y[j] - b->Y[e];
  *bias = ((*dy > 0) | ((*dy == 0) & (*dx < 0))) + 1; /* top-left rule: 0 on top and left edges */
}

/* Lanes whose triangle covers a pixel centre, unless it is small (then the raster decides): a
 * small triangle between pixel centres yields no record at all, so a mesh of sub-pixel triangles
 * writes and bins only those that make fragments. Small: a box of at most 2×2 pixels, clamped to
 * the image (its corners are then all the candidate pixels), and vertices less than 4 pixels
 * apart on each axis (a huge triangle whose corner just reaches into the image also has a 2×2
 * box). The edge function at pixel (i, j) in sub-pixel units,
 * F = dy·(256 i + 128 − Xa) − dx·(256 j + 128 − Ya), covers iff F − bias ≥ 0 (the raster's test:
 * setup_triangle's K is ⌊(F(0, 0) − bias) / 256⌋); for a small triangle every factor is below
 * 2^10, so F is exact in 32 bits (other lanes are zeroed first and ignored). F is evaluated at
 * the box's first corner and stepped to the others (by 256·dy across, −256·dx down): the same
 * integers. A small lane's covered centres go to b->centres (StSetupTri::centres), so that the
 * tile walks need not test them again; the other lanes' are 0 (the walks test them). */
__attribute__((always_inline)) inline XI covers_a_centre(SetupBlock* b) {
  XI span_x = max(b->X[0], max(b->X[1], b->X[2])) - min(b->X[0], min(b->X[1], b->X[2]));
  XI span_y = max(b->Y[0], max(b->Y[1], b->Y[2])) - min(b->Y[0], min(b->Y[1], b->Y[2]));
  XI small = (b->bx1 - b->bx0 <= 1) & (b->by1 - b->by0 <= 1) & (span_x < 1024) & (span_y < 1024);
  XI step_x = (b->bx1 - b->bx0) << 8, step_y = (b->by1 - b->by0) << 8;
  XI cx = (b->bx0 << 8) + 128, cy = (b->by0 << 8) + 128;
  XI in00 = (XI)-1, in10 = (XI)-1, in01 = (XI)-1, in11 = (XI)-1;
  for (int e = 0; e < 3; ++e) {
    XI dx, dy, bias;
    x_edge(b, e, &dx, &dy, &bias);
    dx = select((XI)0, dx, small); /* the other lanes' products could overflow; their result is unused */
    dy = select((XI)0, dy, small);
    XI ox = select((XI)0, cx - b->X[e], small), oy = select((XI)0, cy - b->Y[e], small);
    XI f00 = dy * ox - dx * oy - bias, fx = dy * step_x, fy = dx * step_y;
    in00 &= f00 >= 0;
    in10 &= f00 + fx >= 0;
    in01 &= f00 - fy >= 0;
    in11 &= f00 + fx - fy >= 0;
  }
  const XI w2 = b->bx1 > b->bx0, h2 = b->by1 > b->by0; /* the box's second column, row */
  b->centres = select((XI)0,
                      (XI)ST_CENTRES_KNOWN | (in00 & 1) | (in10 & w2 & 2) | (in01 & h2 & 4) | (in11 & w2 & h2 & 8),
                      small);
  return ~small | in00 | in10 | in01 | in11;
}

/* The lanes' triangles from setup_vertices' output (`verts`): their vertex
 * indices at[k][lane] (valid lanes only; the others read vertex 0), through triangle_accepted's
 * arithmetic, vector for vector. */
__attribute__((always_inline)) inline void setup_block(__global const float4* verts, uint at[3][ST_ROW_W],
                                                       XI valid, int width, int height, StSetupParams sp,
                                                       SetupBlock* b) {
  XI finite = valid, outside = (XI)0;
  for (int k = 0; k < 3; ++k) {
    XF x, y;
    x_gather4(verts, at[k], &x, &y, &b->z[k], &b->iw[k]);
    b->X[k] = X_AS_INT(x);
    b->Y[k] = X_AS_INT(y);
    finite &= ~isnan(b->iw[k]);
    outside |= isless(b->iw[k], 0.0f);
  }
  /* u/w, v/w of the barycentrics (0,0), (1,0), (0,1): 0/w is +0 for w > 0, 1/w is iw */
  b->uw[0] = b->uw[2] = b->vw[0] = b->vw[1] = (XF)0.0f;
  b->uw[1] = b->iw[1];
  b->vw[2] = b->iw[2];
  b->nan = valid & ~finite;
  b->slow = finite & outside;
  XI fast = finite & ~outside;
  XI minX = min(b->X[0], min(b->X[1], b->X[2])), maxX = max(b->X[0], max(b->X[1], b->X[2]));
  XI minY = min(b->Y[0], min(b->Y[1], b->Y[2])), maxY = max(b->Y[0], max(b->Y[1], b->Y[2]));
  /* twice the signed area, exactly: in 32 bits where every lane's vertices lie within 2^15
   * sub-pixels (128 pixels) of each other on both axes (each product below 2^30, so their
   * difference fits), in double otherwise (products of 24-bit integers); either way rounded to
   * float once */
  XI zero, back;
  if (X_(all_lanes)((maxX - minX < 32768) & (maxY - minY < 32768))) {
    XI a2 = (b->X[1] - b->X[0]) * (b->Y[2] - b->Y[0]) - (b->X[2] - b->X[0]) * (b->Y[1] - b->Y[0]);
    zero = a2 == 0;
    back = a2 > 0;
    b->area2 = X_CONV_FLOAT(select(a2, -a2, back));
  } else {
    XD a2 = X_CONV_DOUBLE(b->X[1] - b->X[0]) * X_CONV_DOUBLE(b->Y[2] - b->Y[0]) -
            X_CONV_DOUBLE(b->X[2] - b->X[0]) * X_CONV_DOUBLE(b->Y[1] - b->Y[0]);
    zero = X_CONV_INT(a2 == 0.0); /* long masks, as int masks */
    back = X_CONV_INT(a2 > 0.0);
    b->area2 = X_CONV_FLOAT(select(a2, -a2, a2 > 0.0));
  }
  b->degenerate = fast & zero;
  swap12_i(b->X, back);
  swap12_i(b->Y, back);
  swap12_f(b->z, back);
  swap12_f(b->iw, back);
  swap12_f(b->uw, back);
  swap12_f(b->vw, back);
  b->flags = (back & (XI)ST_FLAG_BACK_FACING) ^ (XI)(sp.flip_winding ? ST_FLAG_BACK_FACING : 0u);
  /* pixel i is a candidate iff its centre 256 i + 128 lies in [minX − m, maxX + m], m the
   * multisample margin; >> 8 floors */
  const int m = sp.sample_margin;
  b->bx0 = max((minX - 128 - m + 255) >> 8, 0);
  b->bx1 = min((maxX - 128 + m) >> 8, width - 1);
  b->by0 = max((minY - 128 - m + 255) >> 8, 0);
  b->by1 = min((maxY - 128 + m) >> 8, height - 1);
  /* with a margin the samples, not the centres, decide: the raster tests them */
  b->centres = (XI)0;
  b->accepted = fast & ~zero & (b->bx0 <= b->bx1) & (b->by0 <= b->by1) & (m > 0 ? (XI)-1 : covers_a_centre(b));
}

/* Source triangle `prim` through the clipper (setup_source_triangle), its clip-space positions
 * from the scene's positions by setup_vertices' transform (the same operations, so the same bits
 * as the vertex table's). */
inline int prim_clipped(__global const float* positions, __constant const float* mvp, uint prim, uint key_id,
                        int width, int height, StSetupParams sp, __global StSetupTri* out,
                        __global StTriPlanes* planes, __global uint* work, __global uint2* spans,
                        volatile __global uint* stats, uint* flags) {
  float4 clip[3];
  for (int k = 0; k < 3; ++k) {
    __global const float* p = positions + 9 * (size_t)key_id + 3 * k; /* in key-id order (DeviceScene) */
    XClip c = x_transform(mvp, (XF)p[0], (XF)p[1], (XF)p[2]);
    clip[k] = (float4)(X_LANE_F(c.x, 0), X_LANE_F(c.y, 0), X_LANE_F(c.z, 0), X_LANE_F(c.w, 0));
  }
  return setup_source_triangle(clip, prim, key_id, width, height, sp, out, planes, work, spans, stats, flags);
}

/* Whether primitives are triangles of the pass (not left out by sp's skip and keep ranges). */
inline XI x_kept(XU prims, StSetupParams sp) {
  XI skipped = (prims - (XU)sp.skip_first) < (XU)sp.skip_count;
  XI dropped = sp.keep_count ? (prims - (XU)sp.keep_first) >= (XU)sp.keep_count : (XI)0;
  return ~skipped & ~dropped;
}

/* The lanes' key ids' corners (DeviceScene::corners: three vertex indices and the primitive, a
 * 16-byte record a key id, padded to whole blocks), transposed (c0, c1, c2, p: x_gather4's or
 * x_rows4's vectors): the vertex indices as setup_block takes them (vertex 0 where a lane is not
 * valid) and the primitives. */
__attribute__((always_inline)) inline XU block_corners(XF c0, XF c1, XF c2, XF p, XI valid, uint at[3][ST_ROW_W]) {
  X_VSTORE(select((XU)0u, X_AS_UINT(c0), X_AS_UINT(valid)), 0, at[0]);
  X_VSTORE(select((XU)0u, X_AS_UINT(c1), X_AS_UINT(valid)), 0, at[1]);
  X_VSTORE(select((XU)0u, X_AS_UINT(c2), X_AS_UINT(valid)), 0, at[2]);
  return X_AS_UINT(p);
}

/* counts[key] and key_flags[key] for the block of key ids key0 … key0 + ST_ROW_W − 1: the setup
 * triangles each one yields and the ST_FLAG_* of its first accepted one (its facing, for methods
 * that order by face). */
__kernel void setup_count(__global const float4* verts, __global const uint4* corners,
                          __global const float* positions, uint triangles, __constant const float* mvp, int width,
                          int height, StSetupParams sp, __global uint* counts, volatile __global uint* stats,
                          __global uint* key_flags) {
  uint key0 = get_global_id(0) * ST_ROW_W;
  if (key0 >= triangles) return;
  uint at[3][ST_ROW_W];
  XI valid = (XLANES + (XI)key0) < (XI)triangles; /* keys below 2^31 (ST_MAX_KEY_IDS) */
  XF c0, c1, c2, c3;
  x_rows4((__global const float4*)corners + key0, &c0, &c1, &c2, &c3); /* inside the padding: corner_stride is a multiple of 16 */
  XU prims = block_corners(c0, c1, c2, c3, valid, at);
  XI kept = x_kept(prims, sp);
  if (!X_(all_lanes)(kept | ~valid)) { /* a pass that leaves triangles out: their lanes read vertex 0 */
    valid &= kept;
    for (int k = 0; k < 3; ++k) X_VSTORE(select((XU)0u, X_VLOAD(0, at[k]), X_AS_UINT(valid)), 0, at[k]);
  }
  SetupBlock b;
  setup_block(verts, at, valid, width, height, sp, &b);
  XU n = X_AS_UINT(b.accepted & 1), f = X_AS_UINT(b.accepted & b.flags);
  if (X_(any_lane)(b.slow)) {
    uint nn[ST_ROW_W], ff[ST_ROW_W];
    X_VSTORE(n, 0, nn);
    X_VSTORE(f, 0, ff);
    for (int i = 0; i < ST_ROW_W; ++i)
      if (X_LANE_I(b.slow, i))
        nn[i] = (uint)prim_clipped(positions, mvp, X_LANE_U(prims, i), key0 + (uint)i, width, height, sp, 0, 0, 0,
                                   0, stats, &ff[i]);
    n = X_VLOAD(0, nn);
    f = X_VLOAD(0, ff);
  }
  if (key0 + ST_ROW_W <= triangles) {
    X_VSTORE(n, 0, counts + key0);
    X_VSTORE(f, 0, key_flags + key0);
  } else {
    for (int i = 0; key0 + (uint)i < triangles; ++i) {
      counts[key0 + i] = X_LANE_U(n, i);
      key_flags[key0 + i] = X_LANE_U(f, i);
    }
  }
  if (X_(any_lane)(b.nan | b.degenerate)) {
    uint nan = 0, degenerate = 0;
    for (int i = 0; i < ST_ROW_W; ++i) {
      nan += X_LANE_I(b.nan, i) & 1;
      degenerate += X_LANE_I(b.degenerate, i) & 1;
    }
    if (nan) atomic_add(&stats[ST_STAT_NAN], nan);
    if (degenerate) atomic_add(&stats[ST_STAT_DEGENERATE], degenerate);
  }
}

/* The setup records of a block's vector lanes: setup_triangle's arithmetic, vector for vector,
 * as the 16 words of StSetupTri, one vector a word (col[w] holds word w of every lane's record);
 * x_planes gives the 9 of StTriPlanes. */
inline void x_plane(XF* out, const XF* f, XF x10, XF y10, XF x20, XF y20, XF D) {
  out[0] = f[0];
  out[1] = ((f[1] - f[0]) * y20 - (f[2] - f[0]) * y10) / D;
  out[2] = ((f[2] - f[0]) * x10 - (f[1] - f[0]) * x20) / D;
}

/* The planes' origin (vertex 0 in pixels), the other vertices relative to it, and the doubled
 * area in pixels² (from the exact area: float products cancel on slivers), per lane: what
 * x_record's depth plane and x_planes' barycentric planes share. */
typedef struct {
  XF x0, y0, x10, y10, x20, y20, D;
} XPlaneBasis;

__attribute__((always_inline)) inline XPlaneBasis x_plane_basis(const SetupBlock* b) {
  XPlaneBasis o;
  o.x0 = X_CONV_FLOAT(b->X[0]) / 256.0f;
  o.y0 = X_CONV_FLOAT(b->Y[0]) / 256.0f;
  o.x10 = X_CONV_FLOAT(b->X[1]) / 256.0f - o.x0;
  o.y10 = X_CONV_FLOAT(b->Y[1]) / 256.0f - o.y0;
  o.x20 = X_CONV_FLOAT(b->X[2]) / 256.0f - o.x0;
  o.y20 = X_CONV_FLOAT(b->Y[2]) / 256.0f - o.y0;
  o.D = b->area2 * (1.0f / 65536.0f);
  return o;
}

#define ST_RECORD_WORDS 16
#define ST_PLANE_WORDS 9
__attribute__((always_inline)) inline void x_record(const SetupBlock* b, const XPlaneBasis* o, XU prims, XU keys,
                                                    XF* col, XI* work) {
  col[0] = X_AS_FLOAT((b->bx0 & 0xFFFF) | b->by0 << 16); /* bbox: 16-bit pairs, all below 8192 */
  col[1] = X_AS_FLOAT((b->bx1 & 0xFFFF) | b->by1 << 16);
  col[2] = o->x0;
  col[3] = o->y0;
  x_plane(col + 4, b->z, o->x10, o->y10, o->x20, o->y20, o->D);
  col[7] = X_AS_FLOAT(keys << ST_FLAG_BITS | X_AS_UINT(b->flags));
  XI biases = (XI)0;
  for (int e = 0; e < 3; ++e) {
    XI dx, dy, bias;
    x_edge(b, e, &dx, &dy, &bias);
    biases |= bias << (ST_EDGE_BIAS_SHIFT + e);
  }
  col[8] = X_AS_FLOAT(b->centres | biases);
  col[9] = X_AS_FLOAT(prims);
  for (int k = 0; k < 3; ++k) {
    col[10 + k] = X_AS_FLOAT(b->X[k]);
    col[13 + k] = X_AS_FLOAT(b->Y[k]);
  }
  *work = ((b->bx1 >> ST_TILE_SHIFT) - (b->bx0 >> ST_TILE_SHIFT) + 1) *
          ((b->by1 >> ST_TILE_SHIFT) - (b->by0 >> ST_TILE_SHIFT) + 1);
}

/* The barycentric planes of the lanes' records (StTriPlanes, one vector a word) over the same
 * basis as the record's depth plane: setup_triangle's arithmetic. */
__attribute__((always_inline)) inline void x_planes(const SetupBlock* b, const XPlaneBasis* o, XF* pl) {
  x_plane(pl, b->iw, o->x10, o->y10, o->x20, o->y20, o->D);
  x_plane(pl + 3, b->uw, o->x10, o->y10, o->x20, o->y20, o->D);
  x_plane(pl + 6, b->vw, o->x10, o->y10, o->x20, o->y20, o->D);
}

/* binning.cl's touch bits of each lane's record (bin_count takes them instead of reading the
 * record): for a span of at most 2 × 2 tiles, bit (ty − ty0)·2 + (tx − tx0) when the triangle
 * touches that tile — binning.cl's touched_row: each edge at the corner of the tile's part of the
 * box that maximises it, plus the multisample slack — and bit 0 alone for a span of one tile (no
 * test, as touched_row); ST_TOUCH_WALK for a larger span. Without the mask of a view: bin_count
 * applies that.
 *
 * In 32-bit integers, relative to the point (sx, sy) where the span's tiles meet: the edge
 * constant there is ⌊(dy·(256 sx + 128 − X_e) − dx·(256 sy + 128 − Y_e) − bias) / 256⌋ =
 * K + A·sx + B·sy exactly, and the corners lie within 16 pixels of it. Exact while every vertex
 * lies within 2^13 sub-pixels (32 pixels) of (sx, sy), so that |dx|, |dy| < 2^14 and every product
 * stays below 2^27: a triangle whose vertices lie in its box of at most 32 × 32 pixels does; any
 * other lane (its box clipped to the image) is ST_TOUCH_WALK, left to binning's 64-bit test. */
__attribute__((always_inline)) inline XI x_touch(const SetupBlock* b, int samples) {
  const XI tx0 = b->bx0 >> ST_TILE_SHIFT, tx1 = b->bx1 >> ST_TILE_SHIFT;
  const XI ty0 = b->by0 >> ST_TILE_SHIFT, ty1 = b->by1 >> ST_TILE_SHIFT;
  const XI one = (tx0 == tx1) & (ty0 == ty1), small = (tx1 - tx0 <= 1) & (ty1 - ty0 <= 1);
  const XI none = select((XI)ST_TOUCH_WALK, (XI)1, one);
  if (!X_(any_lane)(small & ~one)) return none;
  const XI sx = (tx0 + 1) << ST_TILE_SHIFT, sy = (ty0 + 1) << ST_TILE_SHIFT;
  /* the box's part in tile column (row) d, relative to sx (sy): [lo, hi] */
  const XI xlo[2] = {b->bx0 - sx, max(b->bx0 - sx, (XI)0)}, xhi[2] = {min(b->bx1 - sx, (XI)-1), b->bx1 - sx};
  const XI ylo[2] = {b->by0 - sy, max(b->by0 - sy, (XI)0)}, yhi[2] = {min(b->by1 - sy, (XI)-1), b->by1 - sy};
  XI hit[4] = {(XI)-1, tx0 < tx1, ty0 < ty1, (tx0 < tx1) & (ty0 < ty1)};
  XI exact = (XI)-1;
  _Pragma("unroll") for (int e = 0; e < 3; ++e) {
    XI dx, dy, bias;
    x_edge(b, e, &dx, &dy, &bias);
    const XI ox = (sx << 8) + 128 - b->X[e], oy = (sy << 8) + 128 - b->Y[e];
    exact &= (ox < 8192) & (ox > -8192) & (oy < 8192) & (oy > -8192); /* so |dx|, |dy| < 2^14 too */
    const XI A = dy, B = -dx;
    XI k = (dy * ox - dx * oy - bias) >> 8; /* arithmetic: ⌊ / 256⌋ */
    if (samples) k += X_AS_INT(((abs(A) + abs(B) + (XU)1) >> 1) + (XU)1); /* common.cl sample_slack */
    XI ax[2], by[2];
    _Pragma("unroll") for (int d = 0; d < 2; ++d) {
      ax[d] = A * select(xlo[d], xhi[d], A > 0);
      by[d] = k + B * select(ylo[d], yhi[d], B > 0);
    }
    _Pragma("unroll") for (int q = 0; q < 4; ++q) hit[q] &= by[q >> 1] + ax[q & 1] >= 0;
  }
  const XI bits = (hit[0] & 1) | (hit[1] & 2) | (hit[2] & 4) | (hit[3] & 8);
  return select(none, bits, small & ~one & exact);
}

/* Rows i = 0 … 7 of the 8 × 8 matrix whose columns are c0 … c7 (row i = (c0[i], …, c7[i])),
 * stored at row + stride·i where store[i]: three rounds of two-input shuffles, unrolled by hand so
 * that every vector stays in a register. */
#define ST_UNPACK_LO(a, b) (float8)((a).s0, (b).s0, (a).s1, (b).s1, (a).s4, (b).s4, (a).s5, (b).s5)
#define ST_UNPACK_HI(a, b) (float8)((a).s2, (b).s2, (a).s3, (b).s3, (a).s6, (b).s6, (a).s7, (b).s7)
#define ST_PAIRS_LO(a, b) (float8)((a).s0, (a).s1, (b).s0, (b).s1, (a).s4, (a).s5, (b).s4, (b).s5)
#define ST_PAIRS_HI(a, b) (float8)((a).s2, (a).s3, (b).s2, (b).s3, (a).s6, (a).s7, (b).s6, (b).s7)
__attribute__((always_inline)) inline void store_rows8(float8 c0, float8 c1, float8 c2, float8 c3, float8 c4, float8 c5, float8 c6, float8 c7,
                        const int* store, int stride, __global float* row) {
  float8 t0 = ST_UNPACK_LO(c0, c1), t1 = ST_UNPACK_HI(c0, c1), t2 = ST_UNPACK_LO(c2, c3), t3 = ST_UNPACK_HI(c2, c3);
  float8 t4 = ST_UNPACK_LO(c4, c5), t5 = ST_UNPACK_HI(c4, c5), t6 = ST_UNPACK_LO(c6, c7), t7 = ST_UNPACK_HI(c6, c7);
  float8 u0 = ST_PAIRS_LO(t0, t2), u1 = ST_PAIRS_HI(t0, t2), u2 = ST_PAIRS_LO(t1, t3), u3 = ST_PAIRS_HI(t1, t3);
  float8 u4 = ST_PAIRS_LO(t4, t6), u5 = ST_PAIRS_HI(t4, t6), u6 = ST_PAIRS_LO(t5, t7), u7 = ST_PAIRS_HI(t5, t7);
  if (store[0]) vstore8((float8)(u0.lo, u4.lo), 0, row);
  if (store[1]) vstore8((float8)(u1.lo, u5.lo), 0, row + 1 * stride);
  if (store[2]) vstore8((float8)(u2.lo, u6.lo), 0, row + 2 * stride);
  if (store[3]) vstore8((float8)(u3.lo, u7.lo), 0, row + 3 * stride);
  if (store[4]) vstore8((float8)(u0.hi, u4.hi), 0, row + 4 * stride);
  if (store[5]) vstore8((float8)(u1.hi, u5.hi), 0, row + 5 * stride);
  if (store[6]) vstore8((float8)(u2.hi, u6.hi), 0, row + 6 * stride);
  if (store[7]) vstore8((float8)(u3.hi, u7.hi), 0, row + 7 * stride);
}

/* Words g … g + 7 of the records (`stride` words each) of lanes 8h … 8h + 7 (store_rows8), each
 * stored where st[lane]. */
__attribute__((always_inline)) inline void x_store_words8(const XF* col, int h, int g, const int* st, int stride,
                                                          __global float* base) {
  store_rows8(X_HALF8(col[g], h), X_HALF8(col[g + 1], h), X_HALF8(col[g + 2], h), X_HALF8(col[g + 3], h),
              X_HALF8(col[g + 4], h), X_HALF8(col[g + 5], h), X_HALF8(col[g + 6], h), X_HALF8(col[g + 7], h),
              st + 8 * h, stride, base + stride * 8 * h + g);
}

/* The records (`words` words each) of the lanes where `store` is set, lane i's at base + words·i:
 * the columns transposed eight words at a time and stored as rows (word by word, a lane's record
 * would take a scalar store a word); the words past the last whole eight (the planes' ninth) one
 * by one. A block whose every lane is stored (nearly all of them) has its own copy of the loop,
 * with constant tests: with run-time tests between its shuffles and stores, setup_emit took 7–12%
 * more samples (16 bunnies, the bunny). */
__attribute__((always_inline)) inline void x_store_records(const XF* col, int words, XI store, __global float* base) {
  const int whole = words & ~7;
  if (X_(all_lanes)(store)) {
    const int every[16] = {1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1};
    for (int h = 0; h < ST_ROW_W / 8; ++h)
      for (int g = 0; g < whole; g += 8) x_store_words8(col, h, g, every, words, base);
    for (int g = whole; g < words; ++g)
      for (int i = 0; i < ST_ROW_W; ++i) base[words * i + g] = X_LANE_F(col[g], i);
    return;
  }
  int st[ST_ROW_W];
  X_VSTORE(store, 0, st);
  for (int h = 0; h < ST_ROW_W / 8; ++h)
    for (int g = 0; g < whole; g += 8) x_store_words8(col, h, g, st, words, base);
  for (int g = whole; g < words; ++g)
    for (int i = 0; i < ST_ROW_W; ++i)
      if (st[i]) base[words * i + g] = X_LANE_F(col[g], i);
}

/* record_key[r] for every record r: the key id whose first record r is, ST_NONE for the further
 * records of a clipped triangle (setup_emit writes those with the first). A work-item takes
 * ST_RECORD_KEYS_BLOCK key ids in turn (one each was a work-item's overhead per key, and a
 * loop the work-group could not vectorize). */
#define ST_RECORD_KEYS_BLOCK 256
__kernel void setup_record_keys(__global const uint* offsets, uint triangles, __global uint* record_key) {
  const uint k0 = get_global_id(0) * ST_RECORD_KEYS_BLOCK;
  if (k0 >= triangles) return;
  const uint k1 = min(k0 + ST_RECORD_KEYS_BLOCK, triangles);
  /* without a branch on the record count (0 or 1 at random on a dense mesh: a misprediction a
   * key): key id k writes itself at the next record r whatever its count; when it has none, the
   * key id whose record r is comes later in this block and overwrites it (r < this block's
   * records' end, so no other work-item's record is written) */
  const uint r_end = offsets[k1];
  uint r = offsets[k0];
  for (uint key = k0; key < k1; ++key) {
    const uint end = offsets[key + 1];
    if (r < r_end) record_key[r] = key;
    if (end - r > 1) /* a clipped triangle's further records */
      for (uint q = r + 1; q < end; ++q) record_key[q] = ST_NONE;
    r = end;
  }
}

/* A block of ST_ROW_W records, so the records are written in order, every lane one of them
 * (sub-pixel meshes leave many key ids without a record), and only the vertices are read out of
 * order. Each record's work is capped at work_cap (the host's (2^32 − 1) / records), so that its
 * 32-bit prefix cannot wrap. The barycentric planes only `with_planes`: when the frame's shading
 * or method reads them (Pipeline::setup_and_bin); a frame of unlit, untextured materials has no
 * use for them, and they were a third of the bytes this kernel writes. */
__kernel void setup_emit(__global const float4* verts, __global const uint4* corners,
                         __global const float* positions, uint records, __constant const float* mvp, int width,
                         int height, StSetupParams sp, __global const uint* record_key, __global const uint* offsets,
                         __global StSetupTri* out, __global StTriPlanes* planes, __global uint* work,
                         __global uint2* spans, uint work_cap, __global uchar* touch, uint with_planes) {
  uint r0 = get_global_id(0) * ST_ROW_W;
  if (r0 >= records) return;
  uint key[ST_ROW_W], p[ST_ROW_W], at[3][ST_ROW_W];
  int v[ST_ROW_W];
  for (int i = 0; i < ST_ROW_W; ++i) {
    key[i] = r0 + (uint)i < records ? record_key[r0 + i] : ST_NONE;
    v[i] = key[i] != ST_NONE ? -1 : 0;
    if (!v[i]) key[i] = 0; /* read key id 0's corners; the lane is not valid */
  }
  XF c0, c1, c2, c3;
  x_gather4((__global const float4*)corners, key, &c0, &c1, &c2, &c3);
  X_VSTORE(block_corners(c0, c1, c2, c3, X_VLOAD(0, v), at), 0, p);
  SetupBlock b;
  XI valid = X_VLOAD(0, v);
  setup_block(verts, at, valid, width, height, sp, &b);
  XF col[ST_RECORD_WORDS];
  XI w;
  const XPlaneBasis basis = x_plane_basis(&b);
  x_record(&b, &basis, X_VLOAD(0, p), X_VLOAD(0, key), col, &w);
  XI fast = valid & ~b.slow;
  x_store_records(col, ST_RECORD_WORDS, fast, (__global float*)(out + r0));
  if (with_planes) {
    XF pl[ST_PLANE_WORDS];
    x_planes(&b, &basis, pl);
    x_store_records(pl, ST_PLANE_WORDS, fast, (__global float*)(planes + r0));
  }
  const XI bits = x_touch(&b, sp.sample_margin > 0);
  XU sx = X_AS_UINT(b.bx0 >> ST_TILE_SHIFT) | X_AS_UINT(b.bx1 >> ST_TILE_SHIFT) << 16; /* tile_span_words */
  XU sy = X_AS_UINT(b.by0 >> ST_TILE_SHIFT) | X_AS_UINT(b.by1 >> ST_TILE_SHIFT) << 16;
  if (r0 + ST_ROW_W <= records && X_(all_lanes)(fast)) {
    X_VSTORE(min(X_AS_UINT(w), (XU)work_cap), 0, work + r0);
    for (int i = 0; i < ST_ROW_W; ++i) spans[r0 + i] = (uint2)(X_LANE_U(sx, i), X_LANE_U(sy, i));
    X_VSTORE(X_CONV_UCHAR(bits), 0, touch + r0);
    return;
  }
  for (int i = 0; i < ST_ROW_W; ++i) {
    if (!v[i]) continue;
    if (X_LANE_I(b.slow, i)) {
      uint first = offsets[key[i]], n = offsets[key[i] + 1] - first, flags;
      prim_clipped(positions, mvp, p[i], key[i], width, height, sp, out + first, with_planes ? planes + first : 0,
                   work + first, spans + first, 0, &flags);
      for (uint k = first; k < first + n; ++k) {
        work[k] = min(work[k], work_cap);
        touch[k] = ST_TOUCH_WALK; /* bin_count tests the clipped records */
      }
      continue;
    }
    work[r0 + i] = min((uint)X_LANE_I(w, i), work_cap);
    touch[r0 + i] = (uchar)X_LANE_I(bits, i);
    spans[r0 + i] = (uint2)(X_LANE_U(sx, i), X_LANE_U(sy, i));
  }
}
