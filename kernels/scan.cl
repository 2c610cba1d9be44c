/* strata — exclusive prefix sum of uint counts. Large inputs take three deterministic passes:
 * per-block sums, a scan of the block sums, and each block's rescan from its base.
 * out has n + 1 entries; out[n] is the total (n > 0; the host handles n == 0). */
#include "common.cl"

__kernel void scan_block_sums(__global const uint* in, uint n, uint block, __global uint* sums) {
  uint b = get_global_id(0);
  uint begin = b * block;
  if (begin >= n) return;
  uint end = min(begin + block, n);
  uint s = 0;
  for (uint i = begin; i < end; ++i) s += in[i];
  sums[b] = s;
}

__kernel void scan_sums(__global uint* sums, uint nblocks) {
  if (get_global_id(0) != 0) return;
  uint acc = 0;
  for (uint b = 0; b < nblocks; ++b) {
    uint s = sums[b];
    sums[b] = acc;
    acc += s;
  }
  sums[nblocks] = acc;
}

__kernel void scan_apply(__global const uint* in, uint n, uint block, __global const uint* sums,
                         __global uint* out) {
  uint b = get_global_id(0);
  uint begin = b * block;
  if (begin >= n) return;
  uint end = min(begin + block, n);
  uint acc = sums[b];
  for (uint i = begin; i < end; ++i) {
    uint c = in[i];
    out[i] = acc;
    acc += c;
  }
  if (end == n) out[n] = acc;
}

/* Small inputs: one work-item, one launch (each launch costs tens of microseconds on PoCL,
 * more than scanning a few thousand counts). */
__kernel void scan_small(__global const uint* in, uint n, __global uint* out) {
  if (get_global_id(0) != 0) return;
  uint acc = 0;
  for (uint i = 0; i < n; ++i) {
    uint c = in[i];
    out[i] = acc;
    acc += c;
  }
  out[n] = acc;
}
