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

/* A row's resolve: the accumulators of its 16 lanes to their premultiplied colours over the
 * background (wavg: the coverage from the count of fragments of alpha > 0). */
#if ST_TINT
inline Rgba16 wboit_resolve(float16 ar, float16 ag, float16 ab, float16 aw, float16 reveal, int16 seen, float16 rr,
                            float16 rg, float16 rb, uint average, float4 background) {
#else
inline Rgba16 wboit_resolve(float16 ar, float16 ag, float16 ab, float16 aw, float16 reveal, int16 seen, uint average,
                            float4 background) {
#endif
  float16 inv = 1.0f / fmax(aw, 1e-5f);
  float16 cover = 1.0f - reveal;
  /* 1 − (1 − ᾱ)^n over the pixel's n fragments of alpha > 0: one of alpha 0 (invisible, or cut
   * out by an alpha test) would lower the mean and raise the count, as if never drawn it must not */
  if (average)
    for (int i = 0; i < ST_TILE; ++i) {
      int n = ((int*)&seen)[i];
      float T = 1.0f, mean = n > 0 ? ((float*)&aw)[i] / (float)n : 0.0f;
      for (int k = 0; k < n; ++k) T *= 1.0f - mean;
      ((float*)&cover)[i] = 1.0f - T;
      ((float*)&reveal)[i] = T;
#if ST_TINT
      float o[3] = {((float*)&rr)[i], ((float*)&rg)[i], ((float*)&rb)[i]}, Tc[3] = {1.0f, 1.0f, 1.0f};
      for (int q = 0; q < 3; ++q) {
        float mq = n > 0 ? o[q] / (float)n : 0.0f;
        for (int k = 0; k < n; ++k) Tc[q] *= 1.0f - mq;
      }
      ((float*)&rr)[i] = Tc[0];
      ((float*)&rg)[i] = Tc[1];
      ((float*)&rb)[i] = Tc[2];
#endif
    }
  float16 k = inv * cover;
  float16 r = ar * k, g = ag * k, b = ab * k;
  Rgba16 c;
#if ST_TINT
  /* the average colour covers what the alphas cover; the background shows through the revealage
   * of each channel */
  c.r = r + rr * background.x;
  c.g = g + rg * background.y;
  c.b = b + rb * background.z;
#else
  c.r = r + reveal * background.x;
  c.g = g + reveal * background.y;
  c.b = b + reveal * background.z;
#endif
  c.a = cover + reveal * background.w;
  return c;
}

/* A row's colours into the image (lanes within the image's width). */
inline void write_row(Rgba16 c, __global float4* row, int lanes_in_image) {
  for (int i = 0; i < ST_TILE && i < lanes_in_image; ++i)
    row[i] = (float4)(((float*)&c.r)[i], ((float*)&c.g)[i], ((float*)&c.b)[i], ((float*)&c.a)[i]);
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
#if ST_TINT
    Rgba16 c = wboit_resolve(ar[j], ag[j], ab[j], aw[j], reveal[j], seen[j], rr[j], rg[j], rb[j], average, background);
#else
    Rgba16 c = wboit_resolve(ar[j], ag[j], ab[j], aw[j], reveal[j], seen[j], average, background);
#endif
    write_row(c, image + (size_t)(ty0 + j) * width + tx0, width - tx0);
  }
  write_coverage_stats(cnt, tile_stats + ST_TILE_STATS * tile);
}

/* raster_wboit with `samples` (2 … 16) sample positions, (sample_x[k], sample_y[k]) sixteenths of
 * a pixel off the centre (RenderOptions::samples, multisample): each fragment shaded once at the
 * pixel's centre and accumulated into every sample it covers, with its depth there (the weight's
 * view distance); each sample resolved on its own, and the samples summed in sample order and
 * times 1/samples (the resolve's operations, resolve.cl). The walk keeps every triangle that
 * reaches a sample position of the tile (bin_walk_multisample). */
#define WB_MAX_SAMPLES 16
__kernel void raster_wboit_ms(__global const StSetupTri* tris, __global const uint* bins,
                              __global const uint* tile_start, uint tiles_x, int width, int height, SHADE_INPUT_ARGS,
                              float4 background, float near, float far, uint average, __global float4* image,
                              uint samples, int16 sample_x, int16 sample_y, __global uint* tile_stats) {
  uint tile = get_global_id(0);
  int tx0 = (int)(tile % tiles_x) * ST_TILE, ty0 = (int)(tile / tiles_x) * ST_TILE;
  float16 ar[WB_MAX_SAMPLES][ST_TILE], ag[WB_MAX_SAMPLES][ST_TILE], ab[WB_MAX_SAMPLES][ST_TILE],
      aw[WB_MAX_SAMPLES][ST_TILE], reveal[WB_MAX_SAMPLES][ST_TILE];
  int16 seen[WB_MAX_SAMPLES][ST_TILE], cnt[ST_TILE];
#if ST_TINT
  float16 rr[WB_MAX_SAMPLES][ST_TILE], rg[WB_MAX_SAMPLES][ST_TILE], rb[WB_MAX_SAMPLES][ST_TILE];
#endif
  for (uint s = 0; s < samples; ++s)
    for (int j = 0; j < ST_TILE; ++j) {
      ar[s][j] = ag[s][j] = ab[s][j] = aw[s][j] = (float16)0.0f;
      reveal[s][j] = (float16)1.0f;
#if ST_TINT
      rr[s][j] = rg[s][j] = rb[s][j] = average ? (float16)0.0f : (float16)1.0f;
#endif
      seen[s][j] = (int16)0;
    }
  for (int j = 0; j < ST_TILE; ++j) cnt[j] = (int16)0;
  ShadeInputs in = SHADE_INPUTS_INIT;
  float16 px = convert_float16((int16)tx0 + LANES16) + 0.5f;
  BinWalk bw = bin_walk_multisample(tris, bins, tile_start, tile, tx0, ty0);
  while (next_covering(&bw)) {
    __global const StSetupTri* t = bw.t;
    FlatColour fc = flat_colour(t, &in);
#if ST_TINT
    float3 filter = material_filter(t, &in);
#endif
    int rem[3], step[WB_MAX_SAMPLES][3];
    edge_remainders(t, rem);
    for (uint s = 0; s < samples; ++s)
      cover_sample_steps(&bw.c, rem, ((const int*)&sample_x)[s], ((const int*)&sample_y)[s], step[s]);
    for (int j = bw.c.j0; j <= bw.c.j1; ++j) {
      int16 any = (int16)0;
      for (uint s = 0; s < samples; ++s) any |= cover_row_at(&bw.c, step[s]);
      (void)cover_row(&bw.c); /* to the next row */
      if (!any_lane(any)) continue;
      cnt[j] -= any; /* a fragment: a triangle's pixel with a covered sample, shaded once */
      Rgba16 c = premultiplied_row(t, &fc, any, px, (float)(ty0 + j) + 0.5f, &in);
      for (uint s = 0; s < samples; ++s) {
        const int sx = ((const int*)&sample_x)[s], sy = ((const int*)&sample_y)[s];
        TileCover at = bw.c; /* the row's values: cover_row advanced bw.c past it */
        for (int e = 0; e < 3; ++e) at.erow[e] -= at.eb[e];
        int16 m = cover_row_at(&at, step[s]);
        if (!any_lane(m)) continue;
        float16 z = depth_row_at(t, depth_columns_at(t, tx0, (float)sx / 16.0f), ty0 + j, (float)sy / 16.0f);
        float16 d = view_depth(z, near, far);
        float16 d5 = d * (1.0f / 5.0f), d200 = d * (1.0f / 200.0f);
        float16 d200_3 = d200 * d200 * d200;
        float16 w = average ? (float16)1.0f : c.a * clamp(10.0f / (1e-5f + d5 * d5 + d200_3 * d200_3), 1e-2f, 3e3f);
        w = select((float16)0.0f, w, m);
        ar[s][j] += w * c.r;
        ag[s][j] += w * c.g;
        ab[s][j] += w * c.b;
        aw[s][j] += w * c.a;
        reveal[s][j] *= select((float16)1.0f, 1.0f - c.a, m);
#if ST_TINT
        float16 o = 1.0f - c.a;
        if (average) {
          float16 orr = c.a + o * (1.0f - filter.x), org = c.a + o * (1.0f - filter.y), orb = c.a + o * (1.0f - filter.z);
          int16 counted = m & (isgreater(c.a, 0.0f) | isgreater(orr, 0.0f) | isgreater(org, 0.0f) | isgreater(orb, 0.0f));
          seen[s][j] -= counted;
          rr[s][j] += select((float16)0.0f, orr, counted);
          rg[s][j] += select((float16)0.0f, org, counted);
          rb[s][j] += select((float16)0.0f, orb, counted);
        } else {
          seen[s][j] -= m & isgreater(c.a, 0.0f);
          rr[s][j] *= select((float16)1.0f, o * filter.x, m);
          rg[s][j] *= select((float16)1.0f, o * filter.y, m);
          rb[s][j] *= select((float16)1.0f, o * filter.z, m);
        }
#else
        seen[s][j] -= m & isgreater(c.a, 0.0f);
#endif
      }
    }
  }
  const float scale = 1.0f / (float)samples; /* exact: a power of two */
  for (int j = 0; j < ST_TILE && ty0 + j < height; ++j) {
    Rgba16 sum;
    for (uint s = 0; s < samples; ++s) {
#if ST_TINT
      Rgba16 c = wboit_resolve(ar[s][j], ag[s][j], ab[s][j], aw[s][j], reveal[s][j], seen[s][j], rr[s][j], rg[s][j],
                               rb[s][j], average, background);
#else
      Rgba16 c = wboit_resolve(ar[s][j], ag[s][j], ab[s][j], aw[s][j], reveal[s][j], seen[s][j], average, background);
#endif
      if (s == 0) {
        sum = c;
      } else {
        sum.r = sum.r + c.r;
        sum.g = sum.g + c.g;
        sum.b = sum.b + c.b;
        sum.a = sum.a + c.a;
      }
    }
    sum.r = sum.r * scale;
    sum.g = sum.g * scale;
    sum.b = sum.b * scale;
    sum.a = sum.a * scale;
    write_row(sum, image + (size_t)(ty0 + j) * width + tx0, width - tx0);
  }
  write_coverage_stats(cnt, tile_stats + ST_TILE_STATS * tile);
}
