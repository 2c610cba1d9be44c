/* strata — the accumulators of the methods that composite layer by layer (peel_init,
 * finish_under) and the machine's streaming bound (stream_blend). Fragment-buffer compositing
 * is in blend.cl, run by raster.cl's tile kernels. */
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

/* The machine's streaming bound for compositing: `layers` premultiplied colours per pixel,
 * stored layer after layer, read once in order and blended front to back — what an ideal
 * compositor of presorted fragments costs (memory bandwidth, no sorting, no rasterization). */
__kernel void stream_blend(__global const float4* layers_in, uint pixels, uint layers, float4 background,
                           __global float4* out) {
  uint p = get_global_id(0);
  if (p >= pixels) return;
  float4 acc = (float4)(0.0f);
  float T = 1.0f;
  for (uint l = 0; l < layers; ++l) {
    float4 c = layers_in[(size_t)l * pixels + p];
    acc += T * c;
    T *= 1.0f - c.w;
  }
  out[p] = acc + T * background;
}
