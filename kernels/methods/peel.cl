/* strata — depth peeling (peel, peel-classic): the accumulators the one-layer passes
 * (layer.cl) under-composite into, started and finished here. */
#include "common.cl"

/* Empty accumulator, full transmittance, and a previous layer in front of everything. */
__kernel void peel_init(uint pixels, __global float4* acc, __global Transmit* transmittance, __global float* layer_z,
                        __global uint* layer_id) {
  uint p = get_global_id(0);
  if (p >= pixels) return;
  acc[p] = (float4)(0.0f);
  transmittance[p] = (Transmit)(1.0f);
  layer_z[p] = -1.0f;
  layer_id[p] = 0;
}

/* What is left to see through goes to the background. */
__kernel void finish_under(uint pixels, __global float4* acc, __global const Transmit* transmittance,
                           float4 background) {
  uint p = get_global_id(0);
  if (p >= pixels) return;
  acc[p] += transmittance[p] * background;
}
