/* strata — the accumulators of the methods that composite layer by layer (peel_init,
 * finish_under). Fragment-buffer compositing is in blend.cl, run by raster.cl's tile kernels. */
#include "common.cl"

/* Empty accumulator, full transmittance, and a previous layer in front of everything. */
__kernel void peel_init(uint pixels, __global float4* acc, __global float* transmittance, __global float* layer_z,
                        __global uint* layer_id) {
  uint p = get_global_id(0);
  if (p >= pixels) return;
  acc[p] = (float4)(0.0f);
  transmittance[p] = 1.0f;
  layer_z[p] = -1.0f;
  layer_id[p] = 0;
}

/* What is left to see through goes to the background. */
__kernel void finish_under(uint pixels, __global float4* acc, __global const float* transmittance,
                           float4 background) {
  uint p = get_global_id(0);
  if (p >= pixels) return;
  acc[p] += transmittance[p] * background;
}
