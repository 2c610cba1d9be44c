/* strata — bsp: which BSP piece each fragment of a split triangle belongs to (host/methods/bsp.cpp
 * builds the tree and its decisions; the fragment lists composite the pieces in the tree's
 * order, fragments.cl). */
#ifndef STRATA_BSP_CL
#define STRATA_BSP_CL
#include "tile.cl"

/* The BSP tree's device data a view classifies fragments with (host/methods/bsp.cpp). */
typedef struct {
  __global const uint* root;               /* per source triangle: its piece, or ST_BSP_DECISION | first decision */
  __global const StBspDecision* decisions;
  __global const uint* candidates;         /* scene triangles, as the decisions list them */
  __global const uchar* eye_front;         /* per node: the eye on its front side, this view */
  __global const uint* key_ids;            /* per scene triangle */
  __global const uint* setup_offsets;      /* per key id: its first setup record (setup.cl) */
  __global const StTriPlanes* planes;      /* the setup records' barycentric planes */
} BspTree;

/* The lanes of tile row y (pixels tx0 + lane) that setup record r covers: its bounding box and
 * edge functions there, the same integers tile_cover and cover_row evaluate. */
inline int16 cover_lanes(__global const StSetupTri* r, int tx0, int y) {
  if (y < r->bbox[1] || y > r->bbox[3]) return (int16)0;
  int16 x = (int16)tx0 + LANES16;
  int16 m = (x >= (int16)r->bbox[0]) & (x <= (int16)r->bbox[2]);
  for (int e = 0; e < 3 && any_lane(m); ++e) {
    long A, B;
    record_edge_steps(r, e, &A, &B);
    long k = record_edge_at(r, e, A, B, tx0, y);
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
inline uint16 bsp_row_pieces(uint root, int16 lanes, float16 z, const BspTree* bsp, __global const StSetupTri* tris,
                             __global const StSetupTri* t, int tx0, int y) {
  __global const StBspDecision* decisions = bsp->decisions;
  __global const uint* candidates = bsp->candidates;
  __global const uchar* eye_front = bsp->eye_front;
  __global const uint* key_ids = bsp->key_ids;
  __global const uint* setup_offsets = bsp->setup_offsets;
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
        source_uv_row16(t, bsp->planes + (t - tris), px, (float)y + 0.5f, &u, &v);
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

#endif
