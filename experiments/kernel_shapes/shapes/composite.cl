/* The exact method's tile kernel before the tile's triangles were sorted: every pixel's
 * fragments filled into the slot's scratch in bin (key-id) order, then each pixel insertion-sorted
 * by the key and composited (fragments.cl fill_tile + blend.cl composite_pixel, the path the
 * library keeps for the painter's orders and for tiles of more than ST_TILE_SORT_MAX triangles).
 * Arguments as raster_composite's, less the painter's and the BSP's. */
#include "fragments.cl"

__kernel void composite_lists(__global const StSetupTri* tris, __global const uint* bins,
                              __global const uint* tile_start, uint tiles_x, int width, int height,
                              SHADE_INPUT_ARGS, __global const uint* pixel_count, uint tiles, uint slots,
                              uint capacity, __global ulong* frag_key, __global float4* frag_color,
                              float4 background, __global float4* image) {
  uint slot = get_global_id(0);
  __global ulong* k = frag_key + (size_t)slot * capacity;
  __global float4* c = frag_color + (size_t)slot * capacity;
  ShadeInputs in = SHADE_INPUTS_INIT;
  for (uint tile = slot; tile < tiles; tile += slots) {
    int tx0 = (int)(tile % tiles_x) * ST_TILE, ty0 = (int)(tile / tiles_x) * ST_TILE;
    uint cursor[ST_TILE * ST_TILE];
    tile_cursors(pixel_count, tx0, ty0, width, height, 0, cursor);
    fill_tile(tris, bins, tile_start, tile, tx0, ty0, &in, cursor, k, c, 0, 0);
    uint start = 0;
    for (int j = 0; j < ST_TILE && ty0 + j < height; ++j)
      for (int i = 0; i < ST_TILE && tx0 + i < width; ++i) {
        size_t p = (size_t)(ty0 + j) * width + tx0 + i;
        uint n = pixel_count[p];
        image[p] = composite_pixel(k + start, c + start, 0, n, ST_ORDER_KEY, 0, 0, background);
        start += n;
      }
  }
}
