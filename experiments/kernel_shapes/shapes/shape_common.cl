/* strata-kernel-shapes — what every kernel shape shares (docs/kernel-shapes.md).
 *
 * Every shape computes the same thing over the tile bins of Pipeline::setup_and_bin: per pixel
 * the number of covered triangles (count) and the nearest clamped window depth by strict less in
 * bin order, the key-id order setup emits (depth; 2.0f where nothing covers the pixel). That is the raster inner loop of
 * kernels/raster.cl without shading. The arithmetic is the contract of docs/rasterization.md, so
 * all shapes agree bit for bit; only the mapping onto work-items and vectors differs. These are
 * copies, not includes, of raster.cl's helpers: the benchmark must not move when raster.cl does. */
#include "common.cl"

#define SHAPE_ARGS                                                                              \
  __global const StSetupTri *tris, __global const uint *bins, __global const uint *tile_start, \
      uint tiles_x, int width, int height, __global uint *out_count, __global float *out_depth

#define SHAPE_FAR 2.0f /* farther than any clamped depth */

#define LANES8 ((int8)(0, 1, 2, 3, 4, 5, 6, 7))

/* Scalar window depth at the centre of pixel (x, y), in raster.cl's operation order. */
inline float pixel_depth(__global const StSetupTri* t, int x, int y) {
  float zcol = t->z0 + t->zx * (((float)x + 0.5f) - t->ox);
  return clamp_depth(zcol + t->zy * (((float)y + 0.5f) - t->oy));
}

/* One triangle against one tile, per edge in 32 bits: the value at (tile column 0, row j0) and
 * the steps per column and row. An edge containing the whole tile becomes 0 + 0·i + 0·j (always
 * true); an edge crossing it stays below 2^31 in magnitude (rasterization.md §4). The pixel box is
 * [x0, x1] × [j0, j1] in tile coordinates. Returns 0 if some edge excludes the whole tile. */
typedef struct {
  int k[3], a[3], b[3];
  int x0, x1, j0, j1;
} EdgeSetup;

inline int edge_setup(__global const StSetupTri* t, int tx0, int ty0, int rows_from, int rows_to,
                      EdgeSetup* s) {
  s->x0 = max(t->bbox[0] - tx0, 0);
  s->x1 = min(t->bbox[2] - tx0, ST_TILE - 1);
  s->j0 = max(t->bbox[1] - ty0, rows_from);
  s->j1 = min(t->bbox[3] - ty0, rows_to);
  if (s->x0 > s->x1 || s->j0 > s->j1) return 0;
  long rows = s->j1 - s->j0;
  for (int e = 0; e < 3; ++e) {
    long A = t->A[e], B = t->B[e];
    long k = t->K[e] + A * tx0 + B * (ty0 + s->j0);
    long kmin = k + min(A, 0L) * (ST_TILE - 1) + min(B, 0L) * rows;
    long kmax = k + max(A, 0L) * (ST_TILE - 1) + max(B, 0L) * rows;
    if (kmax < 0) return 0;
    int inside = kmin >= 0;
    s->k[e] = inside ? 0 : (int)k;
    s->a[e] = inside ? 0 : (int)A;
    s->b[e] = inside ? 0 : (int)B;
  }
  return 1;
}

/* Writes one tile row of counts and depths (16 lanes), clipped to the image. */
inline void store_row16(int16 cnt, float16 z, int tx0, int y, int width, int height,
                        __global uint* out_count, __global float* out_depth) {
  if (y >= height) return;
  size_t row = (size_t)y * width + tx0;
  if (tx0 + ST_TILE <= width) {
    vstore16(as_uint16(cnt), 0, out_count + row);
    vstore16(z, 0, out_depth + row);
  } else {
    for (int i = 0; i < ST_TILE && tx0 + i < width; ++i) {
      out_count[row + i] = (uint)((int*)&cnt)[i];
      out_depth[row + i] = ((float*)&z)[i];
    }
  }
}
