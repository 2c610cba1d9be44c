/* strata — wboit, weighted blended OIT (McGuire & Bavoil 2013): one pass accumulating
 * Σ w·α·C, Σ w·α and Π (1 − α) per pixel in private memory, then the resolve. With `average`,
 * its predecessor the weighted average (Bavoil & Myers 2008, wavg): w = 1, so the colour is
 * Σ α·C / Σ α, and the coverage 1 − (1 − ᾱ)^n from the mean alpha ᾱ of the pixel's n fragments. */
#include "tile.cl"

/* View-space distance from window depth (OpenGL projection). */
inline float16 view_depth(float16 zwin, float near, float far) {
  float16 zndc = 2.0f * zwin - 1.0f;
  return (2.0f * near * far) / ((far + near) - zndc * (far - near));
}

__kernel void raster_wboit(__global const StSetupTri* tris, __global const uint* bins, __global const uint* tile_start,
                           uint tiles_x, int width, int height, SHADE_INPUT_ARGS, float4 background, float near,
                           float far, uint average, __global float4* image, __global uint* tile_stats) {
  uint tile = get_global_id(0);
  int tx0 = (int)(tile % tiles_x) * ST_TILE, ty0 = (int)(tile / tiles_x) * ST_TILE;
  float16 ar[ST_TILE], ag[ST_TILE], ab[ST_TILE], aw[ST_TILE], reveal[ST_TILE];
  int16 cnt[ST_TILE], seen[ST_TILE]; /* fragments; wavg: those of alpha > 0 */
#if ST_TINT
  /* coloured transmission, per colour channel: wboit's revealage Π t (the paper's coloured
   * variant: the colour covers what the alphas cover, the background is filtered per channel),
   * wavg's sum of the opacities α + (1 − α)·(1 − filter) (α itself for a white filter) */
  float16 rr[ST_TILE], rg[ST_TILE], rb[ST_TILE];
#endif
  for (int j = 0; j < ST_TILE; ++j) {
    ar[j] = ag[j] = ab[j] = aw[j] = (float16)0.0f;
    reveal[j] = (float16)1.0f;
#if ST_TINT
    rr[j] = rg[j] = rb[j] = average ? (float16)0.0f : (float16)1.0f;
#endif
    cnt[j] = seen[j] = (int16)0;
  }
  ShadeInputs in = SHADE_INPUTS_INIT;
  float16 px = convert_float16((int16)tx0 + LANES16) + 0.5f;
  BinWalk bw = bin_walk(tris, bins, tile_start, tile, tx0, ty0);
  while (next_covering(&bw)) {
    __global const StSetupTri* t = bw.t;
    FlatColour fc = flat_colour(t, &in);
    PackedShade ps;
    int packed = packable(&fc) && pack_and_shade(t, &bw.c, tx0, ty0, &in, &ps);
#if ST_TINT
    float3 filter = material_filter(t, &in);
#endif
    for (int j = bw.c.j0; j <= bw.c.j1; ++j) {
      int16 m = cover_row(&bw.c);
      if (!any_lane(m)) continue;
      float16 z = depth_row(t, bw.zcol, ty0 + j);
      cnt[j] -= m;
      Rgba16 c = packed ? unpack_row(&ps, m) : premultiplied_row(t, &fc, m, px, (float)(ty0 + j) + 0.5f, &in);
      /* equation (7) of the paper: the weight falls with view distance */
      float16 d = view_depth(z, near, far);
      float16 d5 = d * (1.0f / 5.0f), d200 = d * (1.0f / 200.0f);
      float16 d200_3 = d200 * d200 * d200;
      float16 w = average ? (float16)1.0f : c.a * clamp(10.0f / (1e-5f + d5 * d5 + d200_3 * d200_3), 1e-2f, 3e3f);
      w = select((float16)0.0f, w, m);
      ar[j] += w * c.r;
      ag[j] += w * c.g;
      ab[j] += w * c.b;
      aw[j] += w * c.a;
      reveal[j] *= select((float16)1.0f, 1.0f - c.a, m);
#if ST_TINT
      if (average) {
        /* counted where any channel's opacity is above 0: a clear but tinted glass counts */
        float16 o = 1.0f - c.a;
        float16 orr = c.a + o * (1.0f - filter.x), org = c.a + o * (1.0f - filter.y), orb = c.a + o * (1.0f - filter.z);
        int16 counted = m & (isgreater(c.a, 0.0f) | isgreater(orr, 0.0f) | isgreater(org, 0.0f) | isgreater(orb, 0.0f));
        seen[j] -= counted;
        rr[j] += select((float16)0.0f, orr, counted);
        rg[j] += select((float16)0.0f, org, counted);
        rb[j] += select((float16)0.0f, orb, counted);
      } else {
        seen[j] -= m & isgreater(c.a, 0.0f);
        float16 o = 1.0f - c.a;
        rr[j] *= select((float16)1.0f, o * filter.x, m);
        rg[j] *= select((float16)1.0f, o * filter.y, m);
        rb[j] *= select((float16)1.0f, o * filter.z, m);
      }
#else
      seen[j] -= m & isgreater(c.a, 0.0f);
#endif
    }
  }
  for (int j = 0; j < ST_TILE && ty0 + j < height; ++j) {
    float16 inv = 1.0f / fmax(aw[j], 1e-5f);
    float16 cover = 1.0f - reveal[j];
    /* 1 − (1 − ᾱ)^n over the pixel's n fragments of alpha > 0: one of alpha 0 (invisible, or cut
     * out by an alpha test) would lower the mean and raise the count, as if never drawn it must not */
    if (average)
      for (int i = 0; i < ST_TILE; ++i) {
        int n = ((int*)&seen[j])[i];
        float T = 1.0f, mean = n > 0 ? ((float*)&aw[j])[i] / (float)n : 0.0f;
        for (int k = 0; k < n; ++k) T *= 1.0f - mean;
        ((float*)&cover)[i] = 1.0f - T;
        ((float*)&reveal[j])[i] = T;
#if ST_TINT
        float o[3] = {((float*)&rr[j])[i], ((float*)&rg[j])[i], ((float*)&rb[j])[i]}, Tc[3] = {1.0f, 1.0f, 1.0f};
        for (int q = 0; q < 3; ++q) {
          float mq = n > 0 ? o[q] / (float)n : 0.0f;
          for (int k = 0; k < n; ++k) Tc[q] *= 1.0f - mq;
        }
        ((float*)&rr[j])[i] = Tc[0];
        ((float*)&rg[j])[i] = Tc[1];
        ((float*)&rb[j])[i] = Tc[2];
#endif
      }
    size_t row = (size_t)(ty0 + j) * width + tx0;
    for (int i = 0; i < ST_TILE && tx0 + i < width; ++i) {
      float k = ((float*)&inv)[i] * ((float*)&cover)[i];
      float4 avg = (float4)(((float*)&ar[j])[i] * k, ((float*)&ag[j])[i] * k, ((float*)&ab[j])[i] * k,
                            ((float*)&cover)[i]);
#if ST_TINT
      /* the average colour covers what the alphas cover; the background shows through the
       * revealage of each channel */
      image[row + i] = avg + (float4)(((float*)&rr[j])[i], ((float*)&rg[j])[i], ((float*)&rb[j])[i],
                                      ((float*)&reveal[j])[i]) * background;
#else
      image[row + i] = avg + ((float*)&reveal[j])[i] * background;
#endif
    }
  }
  write_coverage_stats(cnt, tile_stats + ST_TILE_STATS * tile);
}
