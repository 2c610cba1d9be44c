/* strata — environment maps: direction -> texel lookups with bilinear filtering, and the
 * resampling kernels that convert between the three kinds.
 *
 * Conventions (docs/environment-maps.md): a map is linear premultiplied RGBA float, texel (x, y)
 * of an image at data[4 * (y * width + x)], row 0 the top row.
 *   - lat-long (ST_ENV_LATLONG): OpenEXR's / OpenImageIO's y-up convention.
 *       s = 1/2 + atan2(-d.x, d.z) / 2pi,  t = 1/2 - atan2(d.y, hypot(d.x, d.z)) / pi
 *     (the latter is asin(d.y / |d|), better conditioned at the poles); texel centres at
 *     ((i + 1/2) / W, (j + 1/2) / H); s wraps, t clamps to the edge rows; in the edge rows the
 *     result fades to the pole's mean colour (as OpenImageIO). The device buffer of a lat-long
 *     map is its W·H texels followed by two pole texels (see env_sample_latlong).
 *   - cube (ST_ENV_CUBE): six width x width faces in the order +x, -x, +y, -y, +z, -z, selected
 *     and addressed as in OpenGL (GL 4.6 table 8.19): s = (sc/|ma| + 1)/2, t = (tc/|ma| + 1)/2,
 *     t = 0 is row 0 of the face. Ties of the major axis go to x, then y (as OpenEXR).
 *     Bilinear taps that fall off a face are fetched from the adjacent face; a tap off a corner
 *     is the average of the three texels that meet there.
 *   - sphere (ST_ENV_SPHERE): the classic u = r_x / m + 1/2, v = r_y / m + 1/2 with
 *     m = 2 sqrt(r_x^2 + r_y^2 + (r_z + 1)^2), r the normalized world-space direction (the map's
 *     frame is the world's: its centre looks along +z, +y up); v = 1 is the top row. The texels
 *     outside the unit disc hold the rim colour, the value at -z (converters and the loader fill
 *     them so); within 1.5 texels of the rim the lookup interpolates in the angle from -z
 *     towards it (env_sample_sphere), and the singular direction r = (0, 0, -1) returns it.
 *
 * The inline functions take the map as `__global const float*` plus its dimensions so that any
 * kernel can sample an environment map. */
#ifndef STRATA_ENVMAP_CL
#define STRATA_ENVMAP_CL

#include "common.cl"

#define ST_ENV_LATLONG 0
#define ST_ENV_CUBE 1
#define ST_ENV_SPHERE 2
#define ST_ENV_RIM_SAMPLES 32
/* env_kind flags (ST_ENV_KIND_MASK, ST_ENV_BOX) are in shared.h. */

#define ST_ENV_PI 3.14159265358979323846f

inline float4 env_texel(__global const float* data, int width, int x, int y) {
  return vload4((size_t)y * (size_t)width + (size_t)x, data);
}

/* Bilinear blend of four taps: (1 - fx, fx) across, (1 - fy, fy) down. */
inline float4 env_bilerp(float4 t00, float4 t10, float4 t01, float4 t11, float fx, float fy) {
  float4 top = t00 * (1.0f - fx) + t10 * fx;
  float4 bottom = t01 * (1.0f - fx) + t11 * fx;
  return top * (1.0f - fy) + bottom * fy;
}

/* NaN (a NaN or zero direction) becomes `fallback`, so that texel indices stay defined. */
inline float env_finite_or(float v, float fallback) { return isfinite(v) ? v : fallback; }

/* ---- lat-long --------------------------------------------------------------------------------- */

inline float2 env_latlong_st(float3 d) {
  float s = atan2(-d.x, d.z) / (2.0f * ST_ENV_PI) + 0.5f;
  float t = 0.5f - atan2(d.y, hypot(d.z, d.x)) / ST_ENV_PI;
  return (float2)(env_finite_or(s, 0.5f), env_finite_or(t, 0.5f));
}

/* The direction (unit) of lat-long coordinates (s, t): the inverse of env_latlong_st. */
inline float3 env_latlong_direction(float s, float t) {
  float lon = (s - 0.5f) * (2.0f * ST_ENV_PI);
  float lat = (0.5f - t) * ST_ENV_PI;
  float c = cos(lat);
  return (float3)(-sin(lon) * c, sin(lat), cos(lon) * c);
}

/* Bilinear lat-long lookup. `data` holds the w·h texels followed by the two pole texels (the
 * mean of the top row, then of the bottom row; host/environment_map.hpp uploads them so).
 * Within the first and last texel row the bilinear result fades towards the pole's mean with
 * weight (1 − t·h)² (resp. (1 − (1 − t)·h)²), as OpenImageIO's environment() does: every
 * longitude then meets at one colour at the pole, so the lookup is continuous there. */
inline float4 env_sample_latlong(__global const float* data, int w, int h, float3 d) {
  float2 st = env_latlong_st(d);
  float x = st.x * (float)w - 0.5f, y = st.y * (float)h - 0.5f;
  float fx = ST_FLOOR(x), fy = ST_FLOOR(y);
  float ax = x - fx, ay = y - fy;
  int x0 = (int)fx, y0 = (int)fy;
  x0 = x0 % w;
  if (x0 < 0) x0 += w;
  int x1 = x0 + 1 == w ? 0 : x0 + 1;
  int y1 = clamp(y0 + 1, 0, h - 1);
  y0 = clamp(y0, 0, h - 1);
  float4 c = env_bilerp(env_texel(data, w, x0, y0), env_texel(data, w, x1, y0), env_texel(data, w, x0, y1),
                        env_texel(data, w, x1, y1), ax, ay);
  float th = st.y * (float)h;
  float fade = 0.0f;
  size_t pole = (size_t)w * (size_t)h;
  if (th < 1.0f) {
    fade = 1.0f - th;
  } else if (th > (float)h - 1.0f) {
    fade = 1.0f - ((float)h - th);
    pole += 1;
  }
  if (fade > 0.0f) {
    fade *= fade;
    c = c * (1.0f - fade) + vload4(pole, data) * fade;
  }
  return c;
}

/* ---- cube ------------------------------------------------------------------------------------- */

/* OpenGL's face selection: the face (0..5 = +x, -x, +y, -y, +z, -z) and its (s, t) in [0, 1]. */
inline int env_cube_face_st(float3 d, float2* st) {
  float ax = fabs(d.x), ay = fabs(d.y), az = fabs(d.z);
  float sc, tc, ma;
  int face;
  if (ax >= ay && ax >= az) {
    face = d.x > 0.0f ? 0 : 1;
    sc = d.x > 0.0f ? -d.z : d.z;
    tc = -d.y;
    ma = ax;
  } else if (ay >= az) {
    face = d.y > 0.0f ? 2 : 3;
    sc = d.x;
    tc = d.y > 0.0f ? d.z : -d.z;
    ma = ay;
  } else {
    face = d.z > 0.0f ? 4 : 5;
    sc = d.z > 0.0f ? d.x : -d.x;
    tc = -d.y;
    ma = az;
  }
  float s = 0.5f * (sc / ma + 1.0f), t = 0.5f * (tc / ma + 1.0f);
  if (!(ma > 0.0f) || !isfinite(s) || !isfinite(t)) { /* zero or NaN direction */
    face = 0;
    s = 0.5f;
    t = 0.5f;
  }
  *st = (float2)(s, t);
  return face;
}

/* The point on face `face`'s plane (|major| = 1) with sc/|ma| = a and tc/|ma| = b: the inverse
 * of env_cube_face_st (not normalized). |a|, |b| > 1 gives points beyond the face's edges. */
inline float3 env_cube_face_point(int face, float a, float b) {
  switch (face) {
    case 0: return (float3)(1.0f, -b, -a);
    case 1: return (float3)(-1.0f, -b, a);
    case 2: return (float3)(a, 1.0f, b);
    case 3: return (float3)(a, -1.0f, -b);
    case 4: return (float3)(a, -b, 1.0f);
    default: return (float3)(-a, -b, -1.0f);
  }
}

inline float4 env_cube_load(__global const float* data, int n, int face, int i, int j) {
  return vload4(((size_t)face * (size_t)n + (size_t)j) * (size_t)n + (size_t)i, data);
}

/* Texel (i, j) of `face` where at most one of i, j is outside [0, n): a texel beyond an edge is
 * the adjacent face's texel under that texel's centre, projected onto the cube. */
inline float4 env_cube_edge_texel(__global const float* data, int n, int face, int i, int j) {
  if (i >= 0 && i < n && j >= 0 && j < n) return env_cube_load(data, n, face, i, j);
  float scale = 2.0f / (float)n;
  float3 p = env_cube_face_point(face, ((float)i + 0.5f) * scale - 1.0f, ((float)j + 0.5f) * scale - 1.0f);
  float2 st;
  int f2 = env_cube_face_st(p, &st);
  int i2 = clamp((int)ST_FLOOR(st.x * (float)n), 0, n - 1);
  int j2 = clamp((int)ST_FLOOR(st.y * (float)n), 0, n - 1);
  return env_cube_load(data, n, f2, i2, j2);
}

/* A bilinear tap: off an edge from the neighbour face, off a corner the average of the three
 * texels that meet at that corner of the cube. */
inline float4 env_cube_tap(__global const float* data, int n, int face, int i, int j) {
  bool iout = i < 0 || i >= n, jout = j < 0 || j >= n;
  if (!(iout && jout)) return env_cube_edge_texel(data, n, face, i, j);
  int ic = clamp(i, 0, n - 1), jc = clamp(j, 0, n - 1);
  return (env_cube_load(data, n, face, ic, jc) + env_cube_edge_texel(data, n, face, i, jc) +
          env_cube_edge_texel(data, n, face, ic, j)) / 3.0f;
}

/* Seamless bilinear cube-map lookup; `n` is the face size. */
inline float4 env_sample_cube(__global const float* data, int n, float3 d) {
  float2 st;
  int face = env_cube_face_st(d, &st);
  float x = st.x * (float)n - 0.5f, y = st.y * (float)n - 0.5f;
  float fx = ST_FLOOR(x), fy = ST_FLOOR(y);
  int x0 = (int)fx, y0 = (int)fy;
  return env_bilerp(env_cube_tap(data, n, face, x0, y0), env_cube_tap(data, n, face, x0 + 1, y0),
                    env_cube_tap(data, n, face, x0, y0 + 1), env_cube_tap(data, n, face, x0 + 1, y0 + 1),
                    x - fx, y - fy);
}

/* ---- sphere ----------------------------------------------------------------------------------- */

/* The classic sphere-map (u, v) of a reflection direction; returns 0 at the singular direction (0, 0, -1),
 * where (u, v) is undefined (any point of the rim), 1 elsewhere. */
inline int env_sphere_uv(float3 r, float2* uv) {
  float len = length(r);
  if (len > 0.0f && isfinite(len)) r = r / len;
  float zp = r.z + 1.0f;
  float m = 2.0f * sqrt(r.x * r.x + r.y * r.y + zp * zp);
  if (!(m > 1e-30f) || !isfinite(m)) {
    *uv = (float2)(0.5f, 0.5f);
    return 0;
  }
  *uv = (float2)(r.x / m + 0.5f, r.y / m + 0.5f);
  return 1;
}

/* The unit reflection direction of sphere-map coordinates (u, v): the mirrored ball's normal
 * n = (a, b, sqrt(1 - a^2 - b^2)) with a = 2u - 1, b = 2v - 1 reflects the view ray (0, 0, -1)
 * into r = 2 n_z n - (0, 0, 1). Returns 0 (and (0, 0, -1)) outside the unit disc. */
inline int env_sphere_direction(float u, float v, float3* r) {
  float a = 2.0f * u - 1.0f, b = 2.0f * v - 1.0f;
  float rho2 = a * a + b * b;
  if (!(rho2 <= 1.0f)) {
    *r = (float3)(0.0f, 0.0f, -1.0f);
    return 0;
  }
  float nz = sqrt(1.0f - rho2);
  *r = (float3)(2.0f * nz * a, 2.0f * nz * b, 2.0f * nz * nz - 1.0f);
  return 1;
}

inline float4 env_sphere_bilinear(__global const float* data, int w, int h, float2 uv) {
  float x = uv.x * (float)w - 0.5f, y = (1.0f - uv.y) * (float)h - 0.5f;
  float fx = ST_FLOOR(x), fy = ST_FLOOR(y);
  float ax = x - fx, ay = y - fy;
  int x0 = (int)fx, y0 = (int)fy;
  int x1 = clamp(x0 + 1, 0, w - 1), y1 = clamp(y0 + 1, 0, h - 1);
  x0 = clamp(x0, 0, w - 1);
  y0 = clamp(y0, 0, h - 1);
  return env_bilerp(env_texel(data, w, x0, y0), env_texel(data, w, x1, y0), env_texel(data, w, x0, y1),
                    env_texel(data, w, x1, y1), ax, ay);
}

/* The singular direction's value: the mean of ST_ENV_RIM_SAMPLES bilinear samples on the circle
 * 1.5 texels inside the rim, where every bilinear tap still has its centre inside the disc. */
inline float4 env_sphere_rim_average(__global const float* data, int w, int h) {
  float rho = fmax(0.5f - 1.5f / (float)min(w, h), 0.0f);
  float4 sum = (float4)(0.0f);
  for (int k = 0; k < ST_ENV_RIM_SAMPLES; ++k) {
    float phi = (float)k * (2.0f * ST_ENV_PI / (float)ST_ENV_RIM_SAMPLES);
    sum += env_sphere_bilinear(data, w, h, (float2)(0.5f + rho * cos(phi), 0.5f + rho * sin(phi)));
  }
  return sum / (float)ST_ENV_RIM_SAMPLES;
}

/* Near the rim every texel spans a wide cone of directions (the last texel ring of an N-texel map
 * covers about 4/sqrt(N) rad around -z) and a bilinear lookup there would also read texels
 * outside the disc, so the lookup is not bilinear beyond the circle rho_1 = 1/2 - 1.5/N (in uv
 * units; the circle the rim average uses, where no tap is outside the disc). There, with theta the
 * angle between r and -z, the result is the quadratic in theta through the map's rim colour at
 * theta = 0 (texel (0, 0): a texel outside the disc, which holds the colour at -z, see
 * docs/environment-maps.md) and the bilinear samples on the circles rho_1 and rho_2 =
 * 1/2 - 3/N along r's radius, at their angles theta_1 and theta_2. It meets the bilinear lookup
 * at rho_1 and the rim colour at -z, and interpolates along the great circle through -z, where the
 * environment is smooth, instead of in uv, where it has a square-root singularity at the rim.
 * Maps under 8 texels (too small for the circle rho_2; under 4 their corner texel is inside the
 * disc) keep the bilinear lookup and the rim average. */
inline float4 env_sample_sphere(__global const float* data, int w, int h, float3 r) {
  float2 uv;
  int regular = env_sphere_uv(r, &uv);
  int n = min(w, h);
  if (n < 8) return regular ? env_sphere_bilinear(data, w, h, uv) : env_sphere_rim_average(data, w, h);
  float4 rim = env_texel(data, w, 0, 0);
  if (!regular) return rim;
  float rho_1 = 0.5f - 1.5f / (float)n, rho_2 = 0.5f - 3.0f / (float)n;
  float2 c = uv - (float2)(0.5f, 0.5f);
  float rho = length(c);
  if (!(rho > rho_1)) return env_sphere_bilinear(data, w, h, uv);
  float theta = atan2(hypot(r.x, r.y), -r.z); /* r's angle from -z, well conditioned near it */
  float t1 = 2.0f * acos(2.0f * rho_1), t2 = 2.0f * acos(2.0f * rho_2);
  float4 s1 = env_sphere_bilinear(data, w, h, (float2)(0.5f, 0.5f) + c * (rho_1 / rho));
  float4 s2 = env_sphere_bilinear(data, w, h, (float2)(0.5f, 0.5f) + c * (rho_2 / rho));
  float l1 = theta * (theta - t2) / (t1 * (t1 - t2)), l2 = theta * (theta - t1) / (t2 * (t2 - t1));
  return rim * (1.0f - l1 - l2) + s1 * l1 + s2 * l2;
}

/* ---- any kind --------------------------------------------------------------------------------- */

/* `w`, `h`: the image size; for cubes the face size (h unused). */
inline float4 env_sample(int kind, __global const float* data, int w, int h, float3 d) {
  if (kind == ST_ENV_CUBE) return env_sample_cube(data, w, d);
  if (kind == ST_ENV_SPHERE) return env_sample_sphere(data, w, h, d);
  return env_sample_latlong(data, w, h, d);
}

/* The direction of texel `index` (cube: face-major, then rows, then columns) of a map of `kind`
 * and size w x h (cube: w x w per face). Returns 0 for sphere texels outside the unit disc. */
inline int env_texel_direction(int kind, int w, int h, int index, float3* d) {
  if (kind == ST_ENV_CUBE) {
    int face = index / (w * w), rem = index - face * w * w;
    int j = rem / w, i = rem - j * w;
    float scale = 2.0f / (float)w;
    *d = normalize(env_cube_face_point(face, ((float)i + 0.5f) * scale - 1.0f, ((float)j + 0.5f) * scale - 1.0f));
    return 1;
  }
  int j = index / w, i = index - j * w;
  float s = ((float)i + 0.5f) / (float)w, t = ((float)j + 0.5f) / (float)h;
  if (kind == ST_ENV_SPHERE) return env_sphere_direction(s, 1.0f - t, d);
  *d = env_latlong_direction(s, t);
  return 1;
}

/* Floats of a map's texels in the device layout (lat-long: the W·H texels and the two pole
 * texels); what follows them (the box record) starts here. */
inline size_t env_texel_floats(int kind, int w, int h) {
  size_t texels = (size_t)w * (size_t)h;
  if (kind == ST_ENV_CUBE) texels = (size_t)w * (size_t)w * 6;
  else if (kind == ST_ENV_LATLONG) texels += 2;
  return 4 * texels;
}

/* ---- box projection (parallax correction) ------------------------------------------------------ */

/* The map shows the inside of the axis-aligned box [bmin, bmax] as seen from `capture`. A ray
 * from p along r sees the box where it leaves it, at p + t·r with t the smallest exit distance of
 * the three slabs; the map is looked up in the direction from the capture point to that point.
 * A ray that is never inside the box at t ≥ 0 (p outside, looking away) keeps its direction r:
 * the distant-environment lookup. */
inline float3 env_box_direction(float3 p, float3 r, float3 bmin, float3 bmax, float3 capture) {
  float pa[3] = {p.x, p.y, p.z}, ra[3] = {r.x, r.y, r.z};
  float lo[3] = {bmin.x, bmin.y, bmin.z}, hi[3] = {bmax.x, bmax.y, bmax.z};
  float t_entry = 0.0f, t_exit = INFINITY;
  for (int a = 0; a < 3; ++a) {
    if (ra[a] == 0.0f) { /* parallel to the slab: inside it throughout, or never */
      if (!(pa[a] >= lo[a] && pa[a] <= hi[a])) return r;
      continue;
    }
    float t0 = (lo[a] - pa[a]) / ra[a], t1 = (hi[a] - pa[a]) / ra[a];
    t_entry = fmax(t_entry, fmin(t0, t1));
    t_exit = fmin(t_exit, fmax(t0, t1));
  }
  if (!(t_exit >= t_entry) || !isfinite(t_exit)) return r;
  return (p + t_exit * r) - capture;
}

/* The box record of a map in the device layout: min, max, capture point. */
inline void env_box_record(__global const float* data, int kind, int w, int h, float3* bmin, float3* bmax,
                           float3* capture) {
  __global const float* b = data + env_texel_floats(kind, w, h);
  *bmin = vload3(0, b);
  *bmax = vload3(0, b + 4);
  *capture = vload3(0, b + 8);
}

/* ---- kernels ---------------------------------------------------------------------------------- */

/* Resampling: every texel of the destination takes the bilinear source sample in its texel
 * centre's direction. A sphere map's texels outside the unit disc take the source's value in the
 * rim's direction (−z, where every direction near the rim tends): the rim colour that
 * env_sample_sphere reads from texel (0, 0). */
__kernel void envmap_resample(int src_kind, __global const float* src, int src_w, int src_h, int dst_kind,
                              int dst_w, int dst_h, int dst_texels, __global float* dst) {
  int gid = (int)get_global_id(0);
  if (gid >= dst_texels) return;
  float3 d;
  if (!env_texel_direction(dst_kind, dst_w, dst_h, gid, &d)) d = (float3)(0.0f, 0.0f, -1.0f);
  vstore4(env_sample(src_kind, src, src_w, src_h, d), (size_t)gid, dst);
}

/* Test entry points: one sample per direction (xyz of a float4). */
__kernel void envmap_sample(int kind, __global const float* data, int w, int h, int count,
                            __global const float4* dirs, __global float4* out) {
  int gid = (int)get_global_id(0);
  if (gid >= count) return;
  out[gid] = env_sample(kind, data, w, h, dirs[gid].xyz);
}

/* Test entry point of the box projection: per query, a point (xyz of points[i]) and a direction
 * (xyz of dirs[i]); `data` holds the map and its box record. out: the sample; out_dir: the
 * looked-up direction (xyz). */
__kernel void envmap_sample_box(int kind, __global const float* data, int w, int h, int count,
                                __global const float4* points, __global const float4* dirs, __global float4* out,
                                __global float4* out_dir) {
  int gid = (int)get_global_id(0);
  if (gid >= count) return;
  float3 bmin, bmax, capture;
  env_box_record(data, kind, w, h, &bmin, &bmax, &capture);
  float3 d = env_box_direction(points[gid].xyz, dirs[gid].xyz, bmin, bmax, capture);
  out[gid] = env_sample(kind, data, w, h, d);
  out_dir[gid] = (float4)(d, 0.0f);
}

/* The address of each direction: lat-long (s, t, x, y) with x, y the continuous texel position;
 * cube (face, s, t, 0); sphere (u, v, regular ? 1 : 0, 0). */
__kernel void envmap_address(int kind, int w, int h, int count, __global const float4* dirs,
                             __global float4* out) {
  int gid = (int)get_global_id(0);
  if (gid >= count) return;
  float3 d = dirs[gid].xyz;
  float4 r;
  if (kind == ST_ENV_CUBE) {
    float2 st;
    int face = env_cube_face_st(d, &st);
    r = (float4)((float)face, st.x, st.y, 0.0f);
  } else if (kind == ST_ENV_SPHERE) {
    float2 uv;
    int ok = env_sphere_uv(d, &uv);
    r = (float4)(uv.x, uv.y, (float)ok, 0.0f);
  } else {
    float2 st = env_latlong_st(d);
    r = (float4)(st.x, st.y, st.x * (float)w - 0.5f, st.y * (float)h - 0.5f);
  }
  out[gid] = r;
}

/* The inverse: lat-long (s, t, -, -), cube (face, s, t, -), sphere (u, v, -, -) -> (x, y, z, valid). */
__kernel void envmap_direction(int kind, int count, __global const float4* coords, __global float4* out) {
  int gid = (int)get_global_id(0);
  if (gid >= count) return;
  float4 c = coords[gid];
  float3 d;
  int ok = 1;
  if (kind == ST_ENV_CUBE) {
    d = normalize(env_cube_face_point(clamp((int)c.x, 0, 5), 2.0f * c.y - 1.0f, 2.0f * c.z - 1.0f));
  } else if (kind == ST_ENV_SPHERE) {
    ok = env_sphere_direction(c.x, c.y, &d);
  } else {
    d = env_latlong_direction(c.x, c.y);
  }
  out[gid] = (float4)(d, (float)ok);
}

#endif
