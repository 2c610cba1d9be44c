/* strata — stipple (screen-door transparency): the threshold patterns. The one-layer pass
 * (layer.cl) keeps a fragment where the pattern's value at its pixel is below its alpha. */
#ifndef STRATA_STIPPLE_CL
#define STRATA_STIPPLE_CL
#include "common.cl"

/* Screen-door thresholds: a fragment survives where its alpha exceeds the pattern's value.
 * Ordered patterns have n² cells, thresholds (rank + ½)/n², so n² + 1 levels of coverage. */
inline float16 stipple_row(uint pattern, int tx0, int y, uint key_id) {
  if (pattern == ST_STIPPLE_RANDOM) {
    /* an integer hash of (x, y, key id): surfaces of equal alpha get independent masks, and a
     * triangle gets the same mask wherever it sits in the scene's list */
    uint16 h = convert_uint16((int16)tx0 + LANES16) * 0x9E3779B1u ^ (uint16)((uint)y * 0x85EBCA77u) ^
               (uint16)(key_id * 0xC2B2AE3Du);
    h ^= h >> 16;
    h *= 0x7FEB352Du;
    h ^= h >> 15;
    h *= 0x846CA68Bu;
    h ^= h >> 16;
    return convert_float16(h >> 8) * (1.0f / 16777216.0f);
  }
  int16 x = (int16)tx0 + LANES16;
  int16 rank;
  float n2;
  if (pattern == ST_STIPPLE_CHECKER) {
    rank = (x + (int16)y) & 1;
    n2 = 2.0f;
  } else {
    /* the Bayer matrix by bit interleaving: M(x, y) = reverse-interleave(x ^ y, y) */
    int bits = pattern == ST_STIPPLE_BAYER4 ? 2 : 3;
    int16 xv = x ^ (int16)y, yv = (int16)y;
    rank = (int16)0;
    for (int b = 0; b < bits; ++b) {
      rank = (rank << 2) | (((xv >> b) & 1) << 1) | ((yv >> b) & 1);
    }
    n2 = (float)(1 << (2 * bits));
  }
  return (convert_float16(rank) + 0.5f) / n2;
}

#endif
