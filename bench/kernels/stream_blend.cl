/* strata-bench — the machine's streaming bound for compositing: `layers` premultiplied colours
 * per pixel, stored layer after layer, read once in order and blended front to back; what an
 * ideal compositor of presorted fragments costs (memory bandwidth, no sorting, no rasterization).
 * A measurement, not part of the library: bench/streaming_bound.cpp builds it as its own program. */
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
