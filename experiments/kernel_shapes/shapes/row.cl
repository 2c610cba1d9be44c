/* Shape (d): one work-item per tile row (16 per tile), the row as one int16/float16. Each
 * work-item walks its tile's whole bin and does the 64-bit edge setup for its one row. */
#include "shape_common.cl"

__kernel void row_v16(SHAPE_ARGS) {
  uint gid = (uint)get_global_id(0), tile = gid / ST_TILE;
  int j = (int)(gid % ST_TILE);
  int tx0 = (int)(tile % tiles_x) * ST_TILE, ty0 = (int)(tile / tiles_x) * ST_TILE;
  int16 cnt = (int16)0;
  float16 zb = (float16)SHAPE_FAR;
  float16 px = convert_float16((int16)tx0 + LANES16) + 0.5f;
  float pyc = ((float)(ty0 + j) + 0.5f);
  for (uint b = tile_start[tile]; b < tile_start[tile + 1]; ++b) {
    __global const StSetupTri* t = tris + bins[b];
    EdgeSetup s;
    if (!edge_setup(t, tx0, ty0, j, j, &s)) continue;
    int16 m = (LANES16 >= s.x0) & (LANES16 <= s.x1) & (s.k[0] + s.a[0] * LANES16 >= 0) &
              (s.k[1] + s.a[1] * LANES16 >= 0) & (s.k[2] + s.a[2] * LANES16 >= 0);
    if (!any(m)) continue;
    cnt -= m;
    float16 z = (t->z0 + t->zx * (px - t->ox)) + t->zy * (pyc - t->oy);
    z = select((float16)0.0f, fmin(z, 1.0f), isgreater(z, 0.0f));
    zb = select(zb, z, m & isless(z, zb));
  }
  store_row16(cnt, zb, tx0, ty0 + j, width, height, out_count, out_depth);
}
