/* strata — dual depth peeling (Bavoil & Myers 2008): each pass takes the nearest and the
 * farthest fragment strictly between the previous pass's two layers (by the key),
 * under-composited at the front and over-composited at the back; then the two are blended. */
#include "tile.cl"

/* The back accumulator: premultiplied colour composited over; in the tint variant followed by
 * the transmittance of the back layers per colour channel (s4, s5, s6; the alpha channel's is
 * 1 − .w as without tint). */
#if ST_TINT
typedef float8 BackAcc;
#else
typedef float4 BackAcc;
#endif

/* One row's pass: the front winners (colours cn, key ids near_key) under-composited and the
 * back ones (cx, far_key) over-composited at `row`, the layers recorded (nz, xz from tile row
 * offset j0). Returns the pixels that took a front fragment. */
inline uint dual_row(Rgba16 cn, uint16 near_key, Rgba16 cx, uint16 far_key, const float* nz, const float* xz, int j0,
                     size_t row, int lanes, __global float* front_z, __global uint* front_id, __global float* back_z,
                     __global uint* back_id, __global float4* front_acc, __global Transmit* front_t,
                     __global BackAcc* back_acc
#if ST_TINT
                     , Rgba16 fn, Rgba16 fx /* the front and back winners' filters */
#endif
) {
  uint won = 0;
  for (int i = 0; i < ST_TILE && i < lanes; ++i) {
    int p = j0 + i;
    uint np = ((uint*)&near_key)[i], xp = ((uint*)&far_key)[i];
    if (np == ST_NONE) continue;
    ++won;
    float an = ((float*)&cn.a)[i];
    float4 vn = (float4)(((float*)&cn.r)[i] * an, ((float*)&cn.g)[i] * an, ((float*)&cn.b)[i] * an, an);
    Transmit T = front_t[row + i];
    front_acc[row + i] += T * vn;
#if ST_TINT
    front_t[row + i] = T * tint_transmittance(an, (float3)(((float*)&fn.r)[i], ((float*)&fn.g)[i], ((float*)&fn.b)[i]));
#else
    front_t[row + i] = T * (1.0f - an);
#endif
    front_z[row + i] = nz[p];
    front_id[row + i] = np;
    if (xp != ST_NONE) {
      float ax = ((float*)&cx.a)[i];
      float4 vx = (float4)(((float*)&cx.r)[i] * ax, ((float*)&cx.g)[i] * ax, ((float*)&cx.b)[i] * ax, ax);
#if ST_TINT
      float8 b = back_acc[row + i];
      float4 tx = tint_transmittance(ax, (float3)(((float*)&fx.r)[i], ((float*)&fx.g)[i], ((float*)&fx.b)[i]));
      float4 bc = vx + (float4)(tx.x, tx.y, tx.z, 1.0f - ax) * b.lo;
      back_acc[row + i] = (float8)(bc, tx * b.hi);
#else
      back_acc[row + i] = vx + (1.0f - ax) * back_acc[row + i];
#endif
      back_z[row + i] = xz[p];
      back_id[row + i] = xp;
    } else { /* the layers meet */
      back_z[row + i] = nz[p];
      back_id[row + i] = np;
    }
  }
  return won;
}

/* Dual peeling state per pixel: the previous front and back layers (depth, key id; the back
 * one starts beyond everything), the front accumulator (premultiplied, transmittance in .w's
 * place kept separately) and the back accumulator (premultiplied, composited over). */
__kernel void raster_dual_peel(__global const StSetupTri* tris, __global const uint* bins,
                               __global const uint* tile_start, uint tiles_x, int width, int height,
                               SHADE_INPUT_ARGS, __global float* front_z, __global uint* front_id,
                               __global float* back_z, __global uint* back_id, __global float4* front_acc,
                               __global Transmit* front_t, __global BackAcc* back_acc, __global uint* tile_stats) {
  uint tile = get_global_id(0);
  int tx0 = (int)(tile % tiles_x) * ST_TILE, ty0 = (int)(tile / tiles_x) * ST_TILE;
  float fz[ST_TILE * ST_TILE], bz[ST_TILE * ST_TILE]; /* previous layers */
  uint fp[ST_TILE * ST_TILE], bp[ST_TILE * ST_TILE];
  float nz[ST_TILE * ST_TILE], xz[ST_TILE * ST_TILE]; /* this pass: nearest and farthest */
  uint ni[ST_TILE * ST_TILE], xi[ST_TILE * ST_TILE];
  int16 cnt[ST_TILE];
  for (int j = 0; j < ST_TILE; ++j) {
    cnt[j] = (int16)0;
    vstore16((float16)2.0f, j, nz);
    vstore16((float16)-1.0f, j, xz);
    vstore16((uint16)ST_NONE, j, ni);
    vstore16((uint16)ST_NONE, j, xi);
    for (int i = 0; i < ST_TILE; ++i) {
      int x = tx0 + i, y = ty0 + j, p = j * ST_TILE + i;
      size_t g = (size_t)y * width + x;
      int ok = x < width && y < height;
      fz[p] = ok ? front_z[g] : 2.0f;
      fp[p] = ok ? front_id[g] : ST_NONE;
      bz[p] = ok ? back_z[g] : -1.0f;
      bp[p] = ok ? back_id[g] : 0;
    }
  }
  BinWalk bw = bin_walk(tris, bins, tile_start, tile, tx0, ty0);
  while (next_covering(&bw)) {
    __global const StSetupTri* t = bw.t;
    const uint ti = bw.ti;
    for (int j = bw.c.j0; j <= bw.c.j1; ++j) {
      int16 m = cover_row(&bw.c);
      if (!any_lane(m)) continue;
      float16 z = depth_row(t, bw.zcol, ty0 + j);
      cnt[j] -= m;
      uint16 kid = (uint16)key_id_of(t);
      float16 pfz = vload16(j, fz), pbz = vload16(j, bz);
      /* strictly between the previous layers, by the key */
      int16 after_front = isgreater(z, pfz) | (isequal(z, pfz) & (kid > vload16(j, fp)));
      int16 before_back = isless(z, pbz) | (isequal(z, pbz) & (kid < vload16(j, bp)));
      int16 live = m & after_front & before_back;
      float16 near_z = vload16(j, nz), far_z = vload16(j, xz);
      /* key-id order (setup.cl): a later triangle at equal depth has the larger key, so it never
       * wins the front (strict <) and always wins the back (>=) */
      int16 wn = live & isless(z, near_z);
      int16 wx = live & isgreaterequal(z, far_z);
      vstore16(select(near_z, z, wn), j, nz);
      vstore16(select(vload16(j, ni), (uint16)ti, wn), j, ni);
      vstore16(select(far_z, z, wx), j, xz);
      vstore16(select(vload16(j, xi), (uint16)ti, wx), j, xi);
    }
  }
  ShadeInputs in = SHADE_INPUTS_INIT;
  float16 px = convert_float16((int16)tx0 + LANES16) + 0.5f;
  uint won = 0;
  for (int j = 0; j < ST_TILE && ty0 + j < height; ++j) {
    int y = ty0 + j;
    size_t row = (size_t)y * width + tx0;
    uint16 near_ids = vload16(j, ni), far_ids = vload16(j, xi), near_key, far_key;
    if (!any_lane(near_ids != (uint16)ST_NONE)) continue;
    Rgba16 none = {(float16)0.0f, (float16)0.0f, (float16)0.0f, (float16)0.0f};
    Rgba16 cn = shade_winners(tris, near_ids, px, (float)y + 0.5f, &in, none, &near_key);
    /* a distinct back fragment, unless only one was left between the layers */
    uint16 back_ids = select(far_ids, (uint16)ST_NONE, far_ids == near_ids);
    Rgba16 cx = shade_winners(tris, back_ids, px, (float)y + 0.5f, &in, none, &far_key);
    won += dual_row(cn, near_key, cx, far_key, nz, xz, j * ST_TILE, row, width - tx0, front_z, front_id, back_z,
                    back_id, front_acc, front_t, back_acc
#if ST_TINT
                    , filter_winners(tris, near_ids, &in), filter_winners(tris, back_ids, &in)
#endif
    );
  }
  __global uint* ts = tile_stats + ST_TILE_STATS * tile;
  write_coverage_stats(cnt, ts);
  ts[ST_TS_WON] = won;
  ts[ST_TS_MAX_T] = 0;
}

/* front + T_front · (back + T_back · background), with T_back = 1 − back.α */
__kernel void finish_dual(uint pixels, __global float4* front_acc, __global const Transmit* front_t,
                          __global const BackAcc* back_acc, float4 background) {
  uint p = get_global_id(0);
  if (p >= pixels) return;
#if ST_TINT
  float8 bb = back_acc[p];
  float4 b = bb.lo;
  front_acc[p] += front_t[p] * (b + (float4)(bb.s4, bb.s5, bb.s6, 1.0f - b.w) * background);
#else
  float4 b = back_acc[p];
  front_acc[p] += front_t[p] * (b + (1.0f - b.w) * background);
#endif
}

__kernel void dual_init(uint pixels, __global float* front_z, __global uint* front_id, __global float* back_z,
                        __global uint* back_id, __global float4* front_acc, __global Transmit* front_t,
                        __global BackAcc* back_acc) {
  uint p = get_global_id(0);
  if (p >= pixels) return;
  front_z[p] = -1.0f;
  front_id[p] = 0;
  back_z[p] = 2.0f;
  back_id[p] = ST_NONE;
  front_acc[p] = (float4)(0.0f);
  front_t[p] = (Transmit)(1.0f);
#if ST_TINT
  back_acc[p] = (float8)(0.0f, 0.0f, 0.0f, 0.0f, 1.0f, 1.0f, 1.0f, 1.0f);
#else
  back_acc[p] = (float4)(0.0f);
#endif
}
