/* Shapes (a), (b), (b32): one work-item per pixel in 16×16 work-groups, one group per tile —
 * the usual GPU shape. Each work-item walks its tile's bin alone. */
#include "shape_common.cl"

#define PIXEL_PROLOGUE                                                     \
  int x = (int)get_global_id(0), y = (int)get_global_id(1);                \
  uint tile = (uint)get_group_id(1) * tiles_x + (uint)get_group_id(0);     \
  uint n = 0;                                                              \
  float zb = SHAPE_FAR;

#define PIXEL_EPILOGUE                                                     \
  if (x < width && y < height) {                                           \
    out_count[(size_t)y * width + x] = n;                                  \
    out_depth[(size_t)y * width + x] = zb;                                 \
  }

inline long edge64(__global const StSetupTri* t, int e, int x, int y) {
  return t->K[e] + (long)t->A[e] * x + (long)t->B[e] * y;
}

/* (a) scalar 64-bit edge functions, early-out branches. */
__kernel void pixel_branch(SHAPE_ARGS) {
  PIXEL_PROLOGUE
  for (uint b = tile_start[tile]; b < tile_start[tile + 1]; ++b) {
    __global const StSetupTri* t = tris + bins[b];
    if (x < t->bbox[0] || x > t->bbox[2] || y < t->bbox[1] || y > t->bbox[3]) continue;
    if (edge64(t, 0, x, y) < 0 || edge64(t, 1, x, y) < 0 || edge64(t, 2, x, y) < 0) continue;
    ++n;
    float z = pixel_depth(t, x, y);
    if (z < zb) zb = z;
  }
  PIXEL_EPILOGUE
}

/* (b) the same arithmetic, no branches: masks and select. */
__kernel void pixel_select(SHAPE_ARGS) {
  PIXEL_PROLOGUE
  for (uint b = tile_start[tile]; b < tile_start[tile + 1]; ++b) {
    __global const StSetupTri* t = tris + bins[b];
    int in = (x >= t->bbox[0]) & (x <= t->bbox[2]) & (y >= t->bbox[1]) & (y <= t->bbox[3]) &
             (edge64(t, 0, x, y) >= 0) & (edge64(t, 1, x, y) >= 0) & (edge64(t, 2, x, y) >= 0);
    float z = pixel_depth(t, x, y);
    n += (uint)in;
    zb = select(zb, z, in & (z < zb));
  }
  PIXEL_EPILOGUE
}

/* (b32) per triangle the tile's 64-bit setup (uniform over the group; each work-item repeats it),
 * then 32-bit edges per pixel with select, as the tile shapes do. */
__kernel void pixel_select32(SHAPE_ARGS) {
  PIXEL_PROLOGUE
  int tx0 = (int)get_group_id(0) * ST_TILE, ty0 = (int)get_group_id(1) * ST_TILE;
  int i = x - tx0, j = y - ty0;
  for (uint b = tile_start[tile]; b < tile_start[tile + 1]; ++b) {
    __global const StSetupTri* t = tris + bins[b];
    EdgeSetup s;
    if (!edge_setup(t, tx0, ty0, 0, ST_TILE - 1, &s)) continue;
    int jj = j - s.j0;
    int in = (i >= s.x0) & (i <= s.x1) & (j >= s.j0) & (j <= s.j1) &
             (s.k[0] + s.a[0] * i + s.b[0] * jj >= 0) & (s.k[1] + s.a[1] * i + s.b[1] * jj >= 0) &
             (s.k[2] + s.a[2] * i + s.b[2] * jj >= 0);
    float z = pixel_depth(t, x, y);
    n += (uint)in;
    zb = select(zb, z, in & (z < zb));
  }
  PIXEL_EPILOGUE
}
