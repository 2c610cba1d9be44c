/* strata — stencil-masked planar reflection (the seed's passes): the reflector's visible pixels
 * become a stencil mask, the reflected geometry is rendered where the mask is set (raster.cl,
 * raster_layer with use_stencil), and the reflection is blended over the reflector. */
#include "common.cl"

/* The mask: pixels whose nearest fragment belongs to the reflector (source triangles
 * [first, first + count)). */
__kernel void mirror_stencil(uint pixels, __global const ulong* nearest_key, uint first, uint count,
                             __global uchar* stencil) {
  uint p = get_global_id(0);
  if (p >= pixels) return;
  ulong k = nearest_key[p];
  stencil[p] = (k != ~0UL && (uint)k - first < count) ? 1 : 0;
}

/* Inside the mask: reflectivity · reflection + (1 − reflectivity) · the reflector's own colour.
 * Without the mask (`stenciled` 0, the seed's failure case), the reflected geometry also shows
 * wherever it is nearer than the scene's own nearest fragment: reflections outside the mirror. */
__kernel void mirror_blend(uint pixels, __global float4* image, __global const float4* reflected,
                           __global const uchar* stencil, __global const ulong* main_key,
                           __global const ulong* reflected_key, float reflectivity, uint stenciled) {
  uint p = get_global_id(0);
  if (p >= pixels) return;
  if (stencil[p])
    image[p] = reflectivity * reflected[p] + (1.0f - reflectivity) * image[p];
  else if (!stenciled && reflected_key[p] < main_key[p])
    image[p] = reflected[p];
}
