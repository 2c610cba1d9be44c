/* strata — glossy reflection of environment maps (docs/environment-maps.md, "Glossy
 * prefiltering"): the GGX prefiltering of a map into roughness levels (the split-sum
 * approximation's first sum, with n = v = r), and the shading's lookups of them: a sample
 * interpolated between two roughness levels and the split-sum table's scale A and bias B of F0.
 *
 * GGX with α = roughness² (perceptual roughness squared):
 *   D(h) = α² / (π ((n·h)² (α² − 1) + 1)²), half vectors sampled with pdf D(h)(n·h),
 *   cos θh = sqrt((1 − ξ₁) / (1 + (α² − 1) ξ₁)), φ = 2π ξ₂ (Hammersley points ξ).
 * The prefiltered level is Σ L(l)(n·l) / Σ (n·l) over the sampled l = 2(v·h)h − v with v = n;
 * each sample reads the source's box-filtered mip chain at the level whose texel's solid angle
 * matches the sample's, lod = ½ log2(Ωs/Ωp) with Ωs = 1/(N·pdf(l)), pdf(l) = D/4 at v = n
 * (filtered importance sampling, Colbert & Křivánek 2007; Karis 2013): no fireflies from a few
 * samples hitting a small bright texel. Karis's and cmgen's bias of one level coarser (K = 4)
 * widens the lobe by the mip box: 0.597 for 0.667 in a linear map's scale at roughness 1. */
#ifndef STRATA_GLOSSY_CL
#define STRATA_GLOSSY_CL

#include "envmap.cl"

/* The mip level a sample reads: its footprint against a texel, plus this bias (in levels). */
#ifndef ST_GLOSSY_LOD_BIAS
#define ST_GLOSSY_LOD_BIAS 0.0f
#endif

/* Hammersley point i of n: (i/n, the radical inverse of i in base 2). */
inline float2 glossy_hammersley(uint i, uint n) {
  uint b = i;
  b = (b << 16) | (b >> 16);
  b = ((b & 0x55555555u) << 1) | ((b & 0xAAAAAAAAu) >> 1);
  b = ((b & 0x33333333u) << 2) | ((b & 0xCCCCCCCCu) >> 2);
  b = ((b & 0x0F0F0F0Fu) << 4) | ((b & 0xF0F0F0F0u) >> 4);
  b = ((b & 0x00FF00FFu) << 8) | ((b & 0xFF00FF00u) >> 8);
  return (float2)((float)i / (float)n, (float)b * 2.3283064365386963e-10f);
}

/* The GGX half vector of point xi around the unit normal n (a2 = α²). */
inline float3 glossy_ggx_half(float2 xi, float a2, float3 n) {
  float phi = 2.0f * ST_ENV_PI * xi.y;
  float ct = sqrt((1.0f - xi.x) / (1.0f + (a2 - 1.0f) * xi.x));
  float st = sqrt(fmax(0.0f, 1.0f - ct * ct));
  float3 up = fabs(n.z) < 0.999f ? (float3)(0.0f, 0.0f, 1.0f) : (float3)(1.0f, 0.0f, 0.0f);
  float3 tx = normalize(cross(up, n)), ty = cross(n, tx);
  return normalize(tx * (st * cos(phi)) + ty * (st * sin(phi)) + n * ct);
}

/* The source's mip chain at a continuous level: `mips` holds per level (float offset into
 * `src`, width, height), level 0 the map itself; linear between the two nearest levels. */
inline float4 glossy_sample_mips(int kind, __global const float* src, __global const int* mips, int count, float lod,
                                 float3 d) {
  lod = clamp(lod, 0.0f, (float)(count - 1));
  int l0 = (int)lod;
  float f = lod - (float)l0;
  int l1 = min(l0 + 1, count - 1);
  float4 a = env_sample(kind, src + mips[3 * l0], mips[3 * l0 + 1], mips[3 * l0 + 2], d);
  if (!(f > 0.0f) || l1 == l0) return a;
  float4 b = env_sample(kind, src + mips[3 * l1], mips[3 * l1 + 1], mips[3 * l1 + 2], d);
  return a + f * (b - a);
}

/* One texel of a prefiltered level: its centre's direction is n = v = r; `samples` Hammersley
 * half vectors of GGX(roughness). Texel count of the source's level 0: `src_texels`. */
__kernel void envmap_prefilter(int kind, __global const float* src, __global const int* mips, int mip_count,
                               int src_texels, int dst_w, int dst_h, int dst_texels, float roughness, int samples,
                               __global float* dst) {
  int gid = (int)get_global_id(0);
  if (gid >= dst_texels) return;
  float3 n;
  if (!env_texel_direction(kind, dst_w, dst_h, gid, &n)) n = (float3)(0.0f, 0.0f, -1.0f);
  float a = roughness * roughness, a2 = fmax(a * a, 1e-8f);
  float omega_p = 4.0f * ST_ENV_PI / (float)src_texels;
  float4 acc = (float4)(0.0f);
  float wsum = 0.0f;
  for (int i = 0; i < samples; ++i) {
    float3 h = glossy_ggx_half(glossy_hammersley((uint)i, (uint)samples), a2, n);
    float nh = dot(n, h);
    float3 l = 2.0f * nh * h - n;
    float nl = dot(n, l);
    if (!(nl > 0.0f)) continue;
    float q = nh * nh * (a2 - 1.0f) + 1.0f;
    float pdf = a2 / (ST_ENV_PI * q * q) * 0.25f;
    float omega_s = 1.0f / ((float)samples * pdf);
    float lod = 0.5f * log2(omega_s / omega_p) + ST_GLOSSY_LOD_BIAS;
    acc += glossy_sample_mips(kind, src, mips, mip_count, lod, normalize(l)) * nl;
    wsum += nl;
  }
  float4 out = wsum > 0.0f ? acc / wsum : env_sample(kind, src, mips[1], mips[2], n);
  vstore4(out, (size_t)gid, dst);
}

/* ---- the shading's lookups (shared.h ST_ENV_GLOSSY) --------------------------------------------- */

/* The glossy block of an environment buffer: after the texels and any box record. */
inline __global const float* env_glossy_block(__global const float* env, uint env_kind, int w, int h) {
  int kind = (int)(env_kind & ST_ENV_KIND_MASK);
  return env + env_texel_floats(kind, w, h) + ((env_kind & ST_ENV_BOX) != 0 ? 12 : 0);
}

inline uint env_glossy_levels(__global const float* block) { return ((__global const uint*)block)[0]; }

/* Level `level` of the chain (0: the map itself) in direction d. */
inline float4 env_glossy_sample(int kind, __global const float* env, __global const float* block, int w, int h,
                                int level, float3 d) {
  if (level == 0) return env_sample(kind, env, w, h, d);
  __global const uint* hd = (__global const uint*)block;
  uint at = 3u + 3u * (uint)(level - 1);
  return env_sample(kind, block + hd[at], (int)hd[at + 1], (int)hd[at + 2], d);
}

/* The split-sum table's (A, B) at (n·v, roughness): bilinear between its nodes at
 * (i/(n − 1), j/(n − 1)), both clamped to [0, 1]. The reflected weight of F0 is F0·A + B. */
inline float2 env_split_sum(__global const float* block, float nv, float roughness) {
  __global const uint* hd = (__global const uint*)block;
  int n = (int)hd[1];
  __global const float* t = block + hd[2];
  float x = clamp(nv, 0.0f, 1.0f) * (float)(n - 1), y = clamp(roughness, 0.0f, 1.0f) * (float)(n - 1);
  x = isnan(x) ? 0.0f : x;
  y = isnan(y) ? 0.0f : y;
  int i0 = (int)x, j0 = (int)y;
  int i1 = min(i0 + 1, n - 1), j1 = min(j0 + 1, n - 1);
  float fx = x - (float)i0, fy = y - (float)j0;
  float2 t00 = vload2(j0 * n + i0, t), t10 = vload2(j0 * n + i1, t);
  float2 t01 = vload2(j1 * n + i0, t), t11 = vload2(j1 * n + i1, t);
  float2 a = t00 + fx * (t10 - t00), b = t01 + fx * (t11 - t01);
  return a + fy * (b - a);
}

/* Test entry points: glossy samples (level position roughness·(L − 1), linear between levels)
 * and split-sum lookups, one per query. */
__kernel void envmap_glossy_sample(uint env_kind, __global const float* env, int w, int h, float roughness, int count,
                                   __global const float4* dirs, __global float4* out) {
  int gid = (int)get_global_id(0);
  if (gid >= count) return;
  int kind = (int)(env_kind & ST_ENV_KIND_MASK);
  __global const float* block = env_glossy_block(env, env_kind, w, h);
  int levels = (env_kind & ST_ENV_GLOSSY) != 0 ? (int)env_glossy_levels(block) : 1;
  float x = clamp(roughness, 0.0f, 1.0f) * (float)(levels - 1);
  int level = min((int)x, levels - 1);
  float t = x - (float)level;
  float3 d = dirs[gid].xyz;
  float4 e = env_glossy_sample(kind, env, block, w, h, level, d);
  if (t > 0.0f && level + 1 < levels) e = mix(e, env_glossy_sample(kind, env, block, w, h, level + 1, d), t);
  out[gid] = e;
}

__kernel void envmap_split_sum(__global const float* block, int count, __global const float2* q, __global float2* out) {
  int gid = (int)get_global_id(0);
  if (gid >= count) return;
  out[gid] = env_split_sum(block, q[gid].x, q[gid].y);
}

#endif /* STRATA_GLOSSY_CL */
