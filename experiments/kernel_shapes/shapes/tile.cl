/* Shapes (c), (e), (f): one work-item per 16×16 tile; it walks the tile's bin once. */
#include "shape_common.cl"

#define TILE_PROLOGUE                                                   \
  uint tile = (uint)get_global_id(0);                                   \
  int tx0 = (int)(tile % tiles_x) * ST_TILE, ty0 = (int)(tile / tiles_x) * ST_TILE;

/* (c) strata's shape (kernels/raster.cl): each row of 16 pixels is one int16/float16. */
__kernel void tile_v16(SHAPE_ARGS) {
  TILE_PROLOGUE
  int16 cnt[ST_TILE];
  float16 zb[ST_TILE];
  for (int j = 0; j < ST_TILE; ++j) {
    cnt[j] = (int16)0;
    zb[j] = (float16)SHAPE_FAR;
  }
  float16 px = convert_float16((int16)tx0 + LANES16) + 0.5f;
  for (uint b = tile_start[tile]; b < tile_start[tile + 1]; ++b) {
    __global const StSetupTri* t = tris + bins[b];
    EdgeSetup s;
    if (!edge_setup(t, tx0, ty0, 0, ST_TILE - 1, &s)) continue;
    int16 cols = (LANES16 >= s.x0) & (LANES16 <= s.x1);
    int16 e0 = s.k[0] + s.a[0] * LANES16, e1 = s.k[1] + s.a[1] * LANES16, e2 = s.k[2] + s.a[2] * LANES16;
    float16 zcol = t->z0 + t->zx * (px - t->ox);
    for (int j = s.j0; j <= s.j1; ++j) {
      int16 m = cols & (e0 >= 0) & (e1 >= 0) & (e2 >= 0);
      e0 += s.b[0];
      e1 += s.b[1];
      e2 += s.b[2];
      if (!any(m)) continue;
      cnt[j] -= m; /* mask lanes are −1 */
      float16 z = zcol + t->zy * (((float)(ty0 + j) + 0.5f) - t->oy);
      z = select((float16)0.0f, fmin(z, 1.0f), isgreater(z, 0.0f));
      zb[j] = select(zb[j], z, m & isless(z, zb[j]));
    }
  }
  for (int j = 0; j < ST_TILE; ++j) store_row16(cnt[j], zb[j], tx0, ty0 + j, width, height, out_count, out_depth);
}

/* (e) the same with each row as two int8/float8 halves (256-bit instead of 512-bit vectors). */
__kernel void tile_v8(SHAPE_ARGS) {
  TILE_PROLOGUE
  int8 cnt[2 * ST_TILE];
  float8 zb[2 * ST_TILE];
  for (int j = 0; j < 2 * ST_TILE; ++j) {
    cnt[j] = (int8)0;
    zb[j] = (float8)SHAPE_FAR;
  }
  float8 px[2];
  px[0] = convert_float8((int8)tx0 + LANES8) + 0.5f;
  px[1] = convert_float8((int8)(tx0 + 8) + LANES8) + 0.5f;
  for (uint b = tile_start[tile]; b < tile_start[tile + 1]; ++b) {
    __global const StSetupTri* t = tris + bins[b];
    EdgeSetup s;
    if (!edge_setup(t, tx0, ty0, 0, ST_TILE - 1, &s)) continue;
    for (int h = 0; h < 2; ++h) {
      int8 lanes = LANES8 + 8 * h;
      int8 cols = (lanes >= s.x0) & (lanes <= s.x1);
      if (!any(cols)) continue;
      int8 e0 = s.k[0] + s.a[0] * lanes, e1 = s.k[1] + s.a[1] * lanes, e2 = s.k[2] + s.a[2] * lanes;
      float8 zcol = t->z0 + t->zx * (px[h] - t->ox);
      for (int j = s.j0; j <= s.j1; ++j) {
        int8 m = cols & (e0 >= 0) & (e1 >= 0) & (e2 >= 0);
        e0 += s.b[0];
        e1 += s.b[1];
        e2 += s.b[2];
        if (!any(m)) continue;
        int r = 2 * j + h;
        cnt[r] -= m;
        float8 z = zcol + t->zy * (((float)(ty0 + j) + 0.5f) - t->oy);
        z = select((float8)0.0f, fmin(z, 1.0f), isgreater(z, 0.0f));
        zb[r] = select(zb[r], z, m & isless(z, zb[r]));
      }
    }
  }
  for (int j = 0; j < ST_TILE; ++j)
    store_row16((int16)(cnt[2 * j], cnt[2 * j + 1]), (float16)(zb[2 * j], zb[2 * j + 1]), tx0, ty0 + j, width,
                height, out_count, out_depth);
}

/* (f) scalar loops over the triangle's pixels in the tile, left to the compiler to vectorize. */
__kernel void tile_scalar(SHAPE_ARGS) {
  TILE_PROLOGUE
  uint cnt[ST_TILE * ST_TILE];
  float zb[ST_TILE * ST_TILE];
  for (int p = 0; p < ST_TILE * ST_TILE; ++p) {
    cnt[p] = 0;
    zb[p] = SHAPE_FAR;
  }
  for (uint b = tile_start[tile]; b < tile_start[tile + 1]; ++b) {
    __global const StSetupTri* t = tris + bins[b];
    EdgeSetup s;
    if (!edge_setup(t, tx0, ty0, 0, ST_TILE - 1, &s)) continue;
    for (int j = s.j0; j <= s.j1; ++j) {
      int jj = j - s.j0;
      for (int i = s.x0; i <= s.x1; ++i) {
        int in = (s.k[0] + s.a[0] * i + s.b[0] * jj >= 0) & (s.k[1] + s.a[1] * i + s.b[1] * jj >= 0) &
                 (s.k[2] + s.a[2] * i + s.b[2] * jj >= 0);
        float z = pixel_depth(t, tx0 + i, ty0 + j);
        int p = j * ST_TILE + i;
        cnt[p] += (uint)in;
        zb[p] = select(zb[p], z, in & (z < zb[p]));
      }
    }
  }
  for (int j = 0; j < ST_TILE && ty0 + j < height; ++j)
    for (int i = 0; i < ST_TILE && tx0 + i < width; ++i) {
      out_count[(size_t)(ty0 + j) * width + tx0 + i] = cnt[j * ST_TILE + i];
      out_depth[(size_t)(ty0 + j) * width + tx0 + i] = zb[j * ST_TILE + i];
    }
}
