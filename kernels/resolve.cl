/* strata — the anti-aliasing resolve (RenderOptions::samples, host/multisample.cpp). The frame's
 * method renders one sample position at a time into `image`; after each, this adds it to `sum`
 * in sample order (mode 0: the first, copied; 1: added), and after the last (mode 2) writes the
 * box filter's average (sum + image) · scale, scale = 1 / samples (exact: a power of two), back
 * into `image`. One work-item a pixel, a fixed order of float additions: the same bits at any
 * thread count. */
#include "common.cl"

__kernel void samples_accumulate(uint pixels, __global float4* image, __global float4* sum, uint mode, float scale) {
  uint p = get_global_id(0);
  if (p >= pixels) return;
  if (mode == 0)
    sum[p] = image[p];
  else if (mode == 1)
    sum[p] = sum[p] + image[p];
  else
    image[p] = (sum[p] + image[p]) * scale;
}
