/* strata — wboit, weighted blended OIT (McGuire & Bavoil 2013): one pass accumulating
 * Σ w·α·C, Σ w·α and Π (1 − α) per pixel in private memory, then the resolve. With `average`,
 * its predecessor the weighted average (Bavoil & Myers 2008, wavg): w = 1, so the colour is
 * Σ α·C / Σ α, and the coverage 1 − (1 − ᾱ)^n from the mean alpha ᾱ of the pixel's n fragments. */
#include "tile.cl"

/* One tile row's accumulators (16 lanes): Σ w·α·C, Σ w·α, Π (1 − α), the fragments of alpha > 0
 * (wavg's count) and, coloured, the per-channel revealage (wboit) or opacity sums (wavg). */
typedef struct {
  float16 r, g, b, w, reveal;
  int16 seen;
#if ST_TINT
  /* coloured transmission, per colour channel: wboit's revealage Π t (the paper's coloured
   * variant: the colour covers what the alphas cover, the background is filtered per channel),
   * wavg's sum of the opacities α + (1 − α)·(1 − filter) (α itself for a white filter) */
  float16 rr, rg, rb;
#endif
} WbRow;

inline void wb_start(WbRow* a, uint average) {
  a->r = a->g = a->b = a->w = (float16)0.0f;
  a->reveal = (float16)1.0f;
#if ST_TINT
  a->rr = a->rg = a->rb = average ? (float16)0.0f : (float16)1.0f;
#endif
  a->seen = (int16)0;
}

/* The near and far planes' constants of wb_depth_weight, once per tile. */
typedef struct {
  float k, c4, c0; /* 1 − n/f, (n/5)², (n/200)⁶ */
} WbDepth;

inline WbDepth wb_depth(float near, float far) {
  const float n5 = near * (1.0f / 5.0f), n200 = near * (1.0f / 200.0f), n200_3 = n200 * n200 * n200;
  WbDepth d = {1.0f - near / far, n5 * n5, n200_3 * n200_3};
  return d;
}

/* Equation (7) of the paper: the weight falls with the view distance d of window depth z,
 * clamp(10 / (1e-5 + (d/5)² + (d/200)⁶), 0.01, 3000), with one division, not two: the OpenGL
 * projection gives d = n / D for D = 1 − z·(1 − n/f) (z in [0, 1], so D in [n/f, 1]), hence
 * 10 / (…) = 10·D⁶ / (1e-5·D⁶ + (n/5)²·D⁴ + (n/200)⁶). The denominator is kept at FLT_MIN or more:
 * where D⁶ and the constant both underflow (a far plane 10⁶ times the near one, at the far plane)
 * the weight is 0 before the clamp, as the distance's is there; never 0/0. */
inline float8 wb_depth_weight(float8 z, WbDepth p) {
  float8 D = 1.0f - z * p.k;
  float8 D2 = D * D, D4 = D2 * D2, D6 = D4 * D2;
  float8 den = fmax((1e-5f * D6 + p.c4 * D4) + p.c0, FLT_MIN);
  return clamp(10.0f * D6 / den, 1e-2f, 3e3f);
}

/* Lanes 8h … 8h + 7 of a row's accumulator. */
#define WB_HALF(v, h) (((float8*)&(v))[h])

/* Half h of a row of fragments (premultiplied (cr, cg, cb, ca) at window depths z where m covers)
 * into the accumulators: the weight α·wb_depth_weight(z), or 1 for the weighted average. */
inline void wb_add_half(WbRow* a, int h, float8 cr, float8 cg, float8 cb, float8 ca, float8 z, int8 m, WbDepth dp,
                        uint average, float3 filter) {
  float8 w = average ? (float8)1.0f : ca * wb_depth_weight(z, dp);
  w = select((float8)0.0f, w, m);
  WB_HALF(a->r, h) += w * cr;
  WB_HALF(a->g, h) += w * cg;
  WB_HALF(a->b, h) += w * cb;
  WB_HALF(a->w, h) += w * ca;
  WB_HALF(a->reveal, h) *= select((float8)1.0f, 1.0f - ca, m);
#if ST_TINT
  if (average) {
    /* counted where any channel's opacity is above 0: a clear but tinted glass counts */
    float8 o = 1.0f - ca;
    float8 orr = ca + o * (1.0f - filter.x), org = ca + o * (1.0f - filter.y), orb = ca + o * (1.0f - filter.z);
    int8 counted = m & (isgreater(ca, 0.0f) | isgreater(orr, 0.0f) | isgreater(org, 0.0f) | isgreater(orb, 0.0f));
    ((int8*)&a->seen)[h] -= counted;
    WB_HALF(a->rr, h) += select((float8)0.0f, orr, counted);
    WB_HALF(a->rg, h) += select((float8)0.0f, org, counted);
    WB_HALF(a->rb, h) += select((float8)0.0f, orb, counted);
  } else {
    float8 o = 1.0f - ca;
    WB_HALF(a->rr, h) *= select((float8)1.0f, o * filter.x, m);
    WB_HALF(a->rg, h) *= select((float8)1.0f, o * filter.y, m);
    WB_HALF(a->rb, h) *= select((float8)1.0f, o * filter.z, m);
  }
#else
  if (average) ((int8*)&a->seen)[h] -= m & isgreater(ca, 0.0f);
#endif
}

/* A row of fragments (premultiplied c at window depths z where m covers) into the accumulators,
 * half by half: a half that m does not reach is left as it is (what its lanes would add is 0 and
 * multiply by is 1), so a small triangle's row costs eight lanes' work, not sixteen. */
inline void wb_add(WbRow* a, Rgba16 c, float16 z, int16 m, WbDepth dp, uint average, float3 filter) {
  if (any_lane8(m.lo)) wb_add_half(a, 0, c.r.lo, c.g.lo, c.b.lo, c.a.lo, z.lo, m.lo, dp, average, filter);
  if (any_lane8(m.hi)) wb_add_half(a, 1, c.r.hi, c.g.hi, c.b.hi, c.a.hi, z.hi, m.hi, dp, average, filter);
}

/* A row's resolve: the accumulators of its 16 lanes to their premultiplied colours over the
 * background (wavg: the coverage from the count of fragments of alpha > 0, `seen`, which only
 * wavg counts). */
inline Rgba16 wb_resolve(WbRow a, uint average, float4 background) {
  float16 inv = 1.0f / fmax(a.w, 1e-5f);
  float16 cover = 1.0f - a.reveal;
  /* 1 − (1 − ᾱ)^n over the pixel's n fragments of alpha > 0: one of alpha 0 (invisible, or cut
   * out by an alpha test) would lower the mean and raise the count, as if never drawn it must not */
  if (average)
    for (int i = 0; i < ST_TILE; ++i) {
      int n = ((int*)&a.seen)[i];
      float T = 1.0f, mean = n > 0 ? ((float*)&a.w)[i] / (float)n : 0.0f;
      for (int k = 0; k < n; ++k) T *= 1.0f - mean;
      ((float*)&cover)[i] = 1.0f - T;
      ((float*)&a.reveal)[i] = T;
#if ST_TINT
      float o[3] = {((float*)&a.rr)[i], ((float*)&a.rg)[i], ((float*)&a.rb)[i]}, Tc[3] = {1.0f, 1.0f, 1.0f};
      for (int q = 0; q < 3; ++q) {
        float mq = n > 0 ? o[q] / (float)n : 0.0f;
        for (int k = 0; k < n; ++k) Tc[q] *= 1.0f - mq;
      }
      ((float*)&a.rr)[i] = Tc[0];
      ((float*)&a.rg)[i] = Tc[1];
      ((float*)&a.rb)[i] = Tc[2];
#endif
    }
  float16 k = inv * cover;
  float16 r = a.r * k, g = a.g * k, b = a.b * k;
  Rgba16 c;
#if ST_TINT
  /* the average colour covers what the alphas cover; the background shows through the revealage
   * of each channel */
  c.r = r + a.rr * background.x;
  c.g = g + a.rg * background.y;
  c.b = b + a.rb * background.z;
#else
  c.r = r + a.reveal * background.x;
  c.g = g + a.reveal * background.y;
  c.b = b + a.reveal * background.z;
#endif
  c.a = cover + a.reveal * background.w;
  return c;
}

/* A row's colours into the image (lanes within the image's width). */
inline void write_row(Rgba16 c, __global float4* row, int lanes_in_image) {
  store_rgba16(c.r, c.g, c.b, c.a, row, lanes_in_image);
}

__kernel void raster_wboit(__global const StSetupTri* tris, __global const uint* bins, __global const uint* tile_start,
                           uint tiles_x, int width, int height, SHADE_INPUT_ARGS, float4 background, float near,
                           float far, uint average, __global float4* image, __global uint* tile_stats) {
  uint tile = get_global_id(0);
  int tx0 = (int)(tile % tiles_x) * ST_TILE, ty0 = (int)(tile / tiles_x) * ST_TILE;
  WbRow acc[ST_TILE];
  int16 cnt[ST_TILE];
  for (int j = 0; j < ST_TILE; ++j) {
    wb_start(&acc[j], average);
    cnt[j] = (int16)0;
  }
  ShadeInputs in = SHADE_INPUTS_INIT;
  float16 px = convert_float16((int16)tx0 + LANES16) + 0.5f;
  const WbDepth dp = wb_depth(near, far);
  BinWalk bw = bin_walk(tris, bins, tile_start, tile, tx0, ty0);
  for (;;) {
    /* a small record (tile.cl small_record) straight from its centres: per covered row the mask,
     * the depths and the colour at its lanes, into wb_add as the row path would (the same bits) */
    SmallRecord sr;
    while (next_small(&bw, &sr)) {
      if (!sr.covered) continue;
      __global const StSetupTri* t = bw.t;
      FlatColour fc = flat_colour(t, &in);
      float3 filter = tint_filter(t, &in);
      for (int dj = 0; dj < sr.h; ++dj) {
        int16 m;
        float16 z;
        if (!small_row(&sr, dj, &m, &z)) continue;
        const int j = sr.j0 + dj;
        cnt[j] -= m;
        wb_add(&acc[j], premultiplied_row(t, &fc, m, px, (float)(ty0 + j) + 0.5f, &in), z, m, dp, average, filter);
      }
    }
    if (!next_covering(&bw)) break;
    __global const StSetupTri* t = bw.t;
    FlatColour fc = flat_colour(t, &in);
    float3 filter = tint_filter(t, &in);
    const uint cols = lane_bits16(bw.c.colmask);
    const int side = (cols & 0xFFu) == 0 ? 1 : (cols >> 8) == 0 ? 0 : -1; /* the half its columns are in */
    if (fc.flat && side >= 0) {
      /* a flat triangle within one half of the tile's columns (most small ones): its rows at eight
       * lanes, with the row path's operations on them (the other half's lanes are not covered) */
      const float8 cr = (float8)fc.c.x, cg = (float8)fc.c.y, cb = (float8)fc.c.z, ca = (float8)fc.c.w;
      const float8 zcol = side ? bw.zcol.hi : bw.zcol.lo;
      for (int j = bw.c.j0; j <= bw.c.j1; ++j) {
        int8 m = cover_row_half(&bw.c, side);
        if (!any_lane8(m)) continue;
        ((int8*)&cnt[j])[side] -= m;
        wb_add_half(&acc[j], side, cr, cg, cb, ca, depth_row_half(t, zcol, ty0 + j), m, dp, average, filter);
      }
      continue;
    }
    PackedShade ps;
    int packed = packable(&fc) && pack_and_shade(t, &bw.c, tx0, ty0, &in, &ps);
    for (int j = bw.c.j0; j <= bw.c.j1; ++j) {
      int16 m = cover_row(&bw.c);
      if (!any_lane(m)) continue;
      cnt[j] -= m;
      Rgba16 c = packed ? unpack_row(&ps, j) : premultiplied_row(t, &fc, m, px, (float)(ty0 + j) + 0.5f, &in);
      wb_add(&acc[j], c, depth_row(t, bw.zcol, ty0 + j), m, dp, average, filter);
    }
  }
  for (int j = 0; j < ST_TILE && ty0 + j < height; ++j)
    write_row(wb_resolve(acc[j], average, background), image + (size_t)(ty0 + j) * width + tx0, width - tx0);
  stream_fence();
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
  WbRow acc[WB_MAX_SAMPLES][ST_TILE];
  int16 cnt[ST_TILE];
  for (int j = 0; j < ST_TILE; ++j) {
    for (uint s = 0; s < samples; ++s) wb_start(&acc[s][j], average);
    cnt[j] = (int16)0;
  }
  ShadeInputs in = SHADE_INPUTS_INIT;
  float16 px = convert_float16((int16)tx0 + LANES16) + 0.5f;
  const WbDepth dp = wb_depth(near, far);
  BinWalk bw = bin_walk_multisample(tris, bins, tile_start, tile, tx0, ty0);
  while (next_covering(&bw)) {
    __global const StSetupTri* t = bw.t;
    FlatColour fc = flat_colour(t, &in);
    float3 filter = tint_filter(t, &in);
    int rem[3], step[WB_MAX_SAMPLES][3];
    float16 zcol[WB_MAX_SAMPLES]; /* depth_columns at each sample: once per triangle, not per row */
    edge_remainders(t, rem);
    for (uint s = 0; s < samples; ++s) {
      const int sx = ((const int*)&sample_x)[s], sy = ((const int*)&sample_y)[s];
      cover_sample_steps(&bw.c, rem, sx, sy, step[s]);
      zcol[s] = depth_columns_at(t, tx0, (float)sx / 16.0f);
    }
    for (int j = bw.c.j0; j <= bw.c.j1; ++j) {
      TileCover at = bw.c; /* the row's values (cover_row advances bw.c to the next) */
      int16 any = (int16)0;
      for (uint s = 0; s < samples; ++s) any |= cover_row_at(&at, step[s]);
      (void)cover_row(&bw.c);
      if (!any_lane(any)) continue;
      cnt[j] -= any; /* a fragment: a triangle's pixel with a covered sample, shaded once */
      Rgba16 c = premultiplied_row(t, &fc, any, px, (float)(ty0 + j) + 0.5f, &in);
      for (uint s = 0; s < samples; ++s) {
        int16 m = cover_row_at(&at, step[s]);
        if (!any_lane(m)) continue;
        float16 z = depth_row_at(t, zcol[s], ty0 + j, (float)((const int*)&sample_y)[s] / 16.0f);
        wb_add(&acc[s][j], c, z, m, dp, average, filter);
      }
    }
  }
  const float scale = 1.0f / (float)samples; /* exact: a power of two */
  for (int j = 0; j < ST_TILE && ty0 + j < height; ++j) {
    Rgba16 sum = wb_resolve(acc[0][j], average, background);
    for (uint s = 1; s < samples; ++s) {
      Rgba16 c = wb_resolve(acc[s][j], average, background);
      sum.r = sum.r + c.r;
      sum.g = sum.g + c.g;
      sum.b = sum.b + c.b;
      sum.a = sum.a + c.a;
    }
    sum.r = sum.r * scale;
    sum.g = sum.g * scale;
    sum.b = sum.b * scale;
    sum.a = sum.a * scale;
    write_row(sum, image + (size_t)(ty0 + j) * width + tx0, width - tx0);
  }
  stream_fence();
  write_coverage_stats(cnt, tile_stats + ST_TILE_STATS * tile);
}
