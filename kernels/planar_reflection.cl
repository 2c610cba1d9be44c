/* strata — planar mirrors. Every view (the camera's, or a reflected one) renders its mirrors'
 * reflections first, each as a view of its own through the mirror's reflection matrix, clipped by
 * its plane, over the tiles the mirror covers (mirror_tile_mask); reflection_resolve puts what
 * that view saw over what it missed and stores it as the mirror's reflection image, which the
 * shading of the mirror's fragments reads (shade.cl mirror_row). mirror_stencil and mirror_blend
 * are the unmasked reflection (`--no-stencil`, the opaque method only): the reflection
 * blended by nearest keys instead. A rough mirror's reflection is the same view over the whole
 * image, filtered by its GGX lobe (reflection_downsample, reflection_glossy). docs/reflections.md. */
#include "common.cl"
#include "envmap.cl"
#include "glossy.cl"

/* A reflected view's tile mask: the tiles the mirror's bins reach in the view that sees it. */
__kernel void mirror_tile_mask(uint tiles, __global const uint* tile_start, __global uchar* tile_mask) {
  uint t = get_global_id(0);
  if (t >= tiles) return;
  tile_mask[t] = tile_start[t + 1] > tile_start[t] ? 1 : 0;
}

/* What a reflected view's pixel sees where its geometry leaves it transparent: with a static
 * environment (env_kind not ST_ENV_NONE) the map along the view's ray through the pixel centre —
 * `inv_vp` inverts the reflected view's clip matrix, so that ray is the reflected ray itself —
 * box-projected from where it leaves the last mirror's `plane` (n, −n·p) when the environment has
 * a box, times its intensity, opaque; without one, the premultiplied background. */
inline float4 view_miss(uint p, int width, int height, float4 background, __global const float* env,
                        uint env_kind, int env_w, int env_h, float env_intensity, float16 inv_vp, float4 eye,
                        float4 plane) {
  if (env_kind == ST_ENV_NONE) return background;
  int x = (int)(p % (uint)width), y = (int)(p / (uint)width);
  float nx = 2.0f * ((float)x + 0.5f) / (float)width - 1.0f, ny = 1.0f - 2.0f * ((float)y + 0.5f) / (float)height;
  /* column-major: element [c·4 + r] */
  float4 far = inv_vp.s0123 * nx + inv_vp.s4567 * ny + inv_vp.s89ab + inv_vp.scdef;
  float3 d = normalize(far.xyz / far.w - eye.xyz);
  int kind = (int)(env_kind & ST_ENV_KIND_MASK);
  float dn = dot(d, plane.xyz);
  if ((env_kind & ST_ENV_BOX) != 0 && dn != 0.0f) {
    float t = -(dot(plane.xyz, eye.xyz) + plane.w) / dn;
    float3 bmin, bmax, capture;
    env_box_record(env, kind, env_w, env_h, &bmin, &bmax, &capture);
    d = env_box_direction(eye.xyz + t * d, d, bmin, bmax, capture);
  }
  float4 e = env_sample(kind, env, env_w, env_h, d);
  return (float4)(e.xyz * env_intensity, 1.0f);
}

/* A mirror's reflection image: the reflected view's image (composited over a transparent
 * background) over what the view misses: out = image + (1 − image.α)·miss. One work-item per
 * tile of the view's mask (no mirror fragment lies outside it, so nothing else is ever read);
 * without an environment the miss is the background, the same for every pixel. */
__kernel void reflection_resolve(uint tiles, uint tiles_x, int width, int height, __global const uchar* tile_mask,
                                 __global const float4* image, __global float4* out, ulong out_offset,
                                 float4 background, __global const float* env, uint env_kind, int env_w, int env_h,
                                 float env_intensity, float16 inv_vp, float4 eye, float4 plane) {
  uint tile = get_global_id(0);
  if (tile >= tiles || !tile_mask[tile]) return;
  int tx0 = (int)(tile % tiles_x) * ST_TILE, ty0 = (int)(tile / tiles_x) * ST_TILE;
  int x1 = min(tx0 + ST_TILE, width), y1 = min(ty0 + ST_TILE, height);
  __global float4* dst = out + out_offset;
  for (int y = ty0; y < y1; ++y)
    for (int x = tx0; x < x1; ++x) {
      uint p = (uint)y * (uint)width + (uint)x;
      float4 c = image[p];
      float4 miss = env_kind == ST_ENV_NONE ? background
                                            : view_miss(p, width, height, background, env, env_kind, env_w, env_h,
                                                        env_intensity, inv_vp, eye, plane);
      dst[p] = c + (1.0f - c.w) * miss;
    }
}

/* ---- rough mirrors (Mirror::roughness > 0) --------------------------------------------------- */

/* Level l ≥ 1 of a reflection's mip pyramid in `mips` (level 0 is the image itself, w × h): its
 * offset in texels and its size, each level half the one below rounded up. */
inline int reflection_mip(int w, int h, int l, int* lw, int* lh) {
  int off = 0;
  for (int i = 1; i < l; ++i) {
    w = (w + 1) / 2;
    h = (h + 1) / 2;
    off += w * h;
  }
  *lw = (w + 1) / 2;
  *lh = (h + 1) / 2;
  return off;
}

/* One level of the pyramid (at texel `dst_at` of `dst`, dw × dh) from the one below (at `src_at`
 * of `src`, sw × sh): each texel the mean of the 2 × 2 below it, clamped at an odd edge. */
__kernel void reflection_downsample(__global const float4* src, uint src_at, int sw, int sh, __global float4* dst,
                                    uint dst_at, int dw, int dh) {
  int gid = (int)get_global_id(0);
  if (gid >= dw * dh) return;
  src += src_at;
  dst += dst_at;
  int x = gid % dw, y = gid / dw;
  int x0 = min(2 * x, sw - 1), x1 = min(2 * x + 1, sw - 1), y0 = min(2 * y, sh - 1), y1 = min(2 * y + 1, sh - 1);
  dst[gid] = 0.25f * ((src[y0 * sw + x0] + src[y0 * sw + x1]) + (src[y1 * sw + x0] + src[y1 * sw + x1]));
}

/* Bilinear in a w × h level at (x, y) in its texel units (centres at i + 0.5), clamped to the edge. */
inline float4 reflection_bilinear(__global const float4* img, int w, int h, float x, float y) {
  float u = fmin(fmax(x - 0.5f, 0.0f), (float)(w - 1)), v = fmin(fmax(y - 0.5f, 0.0f), (float)(h - 1));
  int i0 = (int)u, j0 = (int)v;
  int i1 = min(i0 + 1, w - 1), j1 = min(j0 + 1, h - 1);
  float fx = u - (float)i0, fy = v - (float)j0;
  float4 a = img[j0 * w + i0] + fx * (img[j0 * w + i1] - img[j0 * w + i0]);
  float4 b = img[j1 * w + i0] + fx * (img[j1 * w + i1] - img[j1 * w + i0]);
  return a + fy * (b - a);
}

/* The pyramid at level of detail `lod` (linear between the two nearest levels) and image-pixel
 * position (x, y). */
inline float4 reflection_trilinear(__global const float4* image, __global const float4* mips, int levels, int w, int h,
                                   float lod, float x, float y) {
  lod = fmin(fmax(lod, 0.0f), (float)(levels - 1));
  int l0 = (int)lod;
  float f = lod - (float)l0;
  float4 s[2];
  for (int k = 0; k < 2; ++k) {
    int l = min(l0 + k, levels - 1);
    if (k == 1 && !(f > 0.0f)) {
      s[1] = s[0];
      break;
    }
    if (l == 0) {
      s[k] = reflection_bilinear(image, w, h, x, y);
    } else {
      int lw, lh;
      int off = reflection_mip(w, h, l, &lw, &lh);
      float scale = ldexp(1.0f, -l);
      s[k] = reflection_bilinear(mips + off, lw, lh, x * scale, y * scale);
    }
  }
  return s[0] + f * (s[1] - s[0]);
}

/* Smith's height-correlated G2 for GGX, 1/(1 + Λ(n·v) + Λ(n·l)) (the ray tracer's ggx_smith_g2). */
inline float reflection_smith_g2(float nv, float nl, float alpha) {
  float a2 = alpha * alpha;
  float lv = 0.5f * (-1.0f + sqrt(1.0f + a2 * (1.0f - nv * nv) / fmax(nv * nv, 1e-12f)));
  float ll = 0.5f * (-1.0f + sqrt(1.0f + a2 * (1.0f - nl * nl) / fmax(nl * nl, 1e-12f)));
  return 1.0f / (1.0f + lv + ll);
}

/* Where homogeneous point X (w = 0: a direction) falls in the image of clip matrix `vp`, in
 * pixels; `w` its clip w (not in front of the eye unless > 0). */
inline float2 reflection_screen(float16 vp, float4 X, int width, int height, float* w) {
  float4 c = vp.s0123 * X.x + vp.s4567 * X.y + vp.s89ab * X.z + vp.scdef * X.w;
  *w = c.w;
  return (float2)((c.x / c.w * 0.5f + 0.5f) * (float)width, (0.5f - c.y / c.w * 0.5f) * (float)height);
}

/* A rough mirror's reflection image (docs/reflections.md, "Rough mirrors"): the reflected view
 * (`image`, rendered over the whole image on a transparent background; `keys` its nearest
 * fragments) filtered by the mirror's GGX lobe. One work-item per pixel of the tiles of
 * `tile_mask` (ST_TILE² per tile, in rows). Per pixel: the
 * view ray from the reflected eye `eye` through the pixel centre meets the mirror plane at P and
 * goes on along the reflected direction r to the nearest reflected surface at distance t (∞
 * where the view sees nothing); the real eye is `eye` reflected back, v its direction from P.
 * `samples` half vectors h of GGX(α = roughness²) around the plane's normal n (`halves`: h and
 * D(h)(n·h), Hammersley points, the same for every pixel of the mirror) give the lobe's directions l = 2(v·h)h − v, each weighted by the BRDF·cos over its pdf without Fresnel,
 * g = G2(n·v, n·l)(v·h)/((n·h)(n·v)) (the ray tracer's weights), and read where the point P + t·l
 * (the direction l at t = ∞) falls in the reflected view — moved once to the distance along l
 * of the surface the view shows there (parallax) — from the image's mip pyramid at the
 * level of the sample's solid angle Ωs = 1/(N·pdf(l)) seen from the eye (filtered importance
 * sampling). A sample behind the eye or off the image is left out. The filtered view then goes
 * over what the view misses — the environment's GGX chain at this roughness along the lobe's
 * dominant direction (box-projected from P when the environment has a box), or the background:
 * out = S + (1 − S.α)·miss. Bounded (weights ≥ 0, normalized) and never NaN: a pixel whose every
 * sample is left out takes the unfiltered view. */
__kernel void reflection_glossy(uint tiles, uint tiles_x, int width, int height, __global const uchar* tile_mask,
                                __global const float4* image, __global const float4* mips, int levels,
                                __global const ulong* keys, __global float4* out, ulong out_offset, float4 background,
                                __global const float* env, uint env_kind, int env_w, int env_h, float env_intensity,
                                float16 vp, float16 inv_vp, float4 eye, float4 plane, float roughness,
                                __global const float4* halves, uint samples) {
  uint gid = get_global_id(0), tile = gid / (ST_TILE * ST_TILE), at = gid % (ST_TILE * ST_TILE);
  if (tile >= tiles || !tile_mask[tile]) return;
  int x = (int)(tile % tiles_x) * ST_TILE + (int)(at % ST_TILE), y = (int)(tile / tiles_x) * ST_TILE + (int)(at / ST_TILE);
  if (x >= width || y >= height) return;
  __global float4* dst = out + out_offset;
  const float3 n = plane.xyz, e = eye.xyz;
  const float alpha = roughness * roughness;
  const int kind = (int)(env_kind & ST_ENV_KIND_MASK);
  __global const float* block = env_glossy_block(env, env_kind, env_w, env_h);
  int level = 0;
  float lt = 0.0f;
  if (env_kind != ST_ENV_NONE && (env_kind & ST_ENV_GLOSSY) != 0) {
    int count = (int)env_glossy_levels(block);
    float lx = fmin(roughness, 1.0f) * (float)(count - 1);
    level = min((int)lx, count - 1);
    lt = level + 1 < count ? lx - (float)level : 0.0f;
  }
  const float inf = INFINITY;
  uint p = (uint)y * (uint)width + (uint)x;
  float4 c = image[p];
  float nx = 2.0f * ((float)x + 0.5f) / (float)width - 1.0f, ny = 1.0f - 2.0f * ((float)y + 0.5f) / (float)height;
  float4 far = inv_vp.s0123 * nx + inv_vp.s4567 * ny + inv_vp.s89ab + inv_vp.scdef;
  float3 d = normalize(far.xyz / far.w - e);
  float dn = dot(d, n), side = dot(n, e) + plane.w;
  float t0 = -side / dn;
  float4 s = c;
  float3 P = e + t0 * d, r = d;
  const bool through = dn > 0.0f && isfinite(t0) && t0 > 0.0f;
  if (through) {
    float3 V = normalize((e - 2.0f * side * n) - P);  /* the real eye, from P */
    float nv = fmax(dot(n, V), 1e-6f);
    float t = inf;
    ulong key = keys[p];
    if (key != ~0UL) {
      float z = as_float((uint)(key >> 32));
      float4 q = inv_vp.s0123 * nx + inv_vp.s4567 * ny + inv_vp.s89ab * (2.0f * z - 1.0f) + inv_vp.scdef;
      t = length(q.xyz / q.w - P);
    }
    /* pixels per radian of direction from the eye, at this pixel */
    float3 u = cross(d, fabs(d.y) < 0.9f ? (float3)(0.0f, 1.0f, 0.0f) : (float3)(1.0f, 0.0f, 0.0f));
    u = normalize(u);
    float w0, w1;
    float2 s0 = reflection_screen(vp, (float4)(d, 0.0f), width, height, &w0);
    float2 s1 = reflection_screen(vp, (float4)(d + 1e-3f * u, 0.0f), width, height, &w1);
    float px_per_rad = length(s1 - s0) * 1e3f;
    float4 acc = (float4)(0.0f);
    float wsum = 0.0f;
    for (uint i = 0; i < samples; ++i) {
      float4 hd = halves[i];
      float3 h = hd.xyz;
      float vh = dot(V, h), nh = dot(n, h);
      float3 l = 2.0f * vh * h - V;
      float nl = dot(n, l);
      if (!(nl > 0.0f) || !(vh > 0.0f) || !(nh > 0.0f)) continue;
      float g = reflection_smith_g2(nv, nl, alpha) * vh / (nh * nv);
      if (!(g > 0.0f) || !isfinite(g)) continue;
      float ww, ts = t;
      float2 sp;
      for (int it = 0;; ++it) {
        sp = reflection_screen(vp, isfinite(ts) ? (float4)(P + ts * l, 1.0f) : (float4)(l, 0.0f), width, height,
                               &ww);
        if (!(ww > 0.0f) || !(sp.x >= 0.0f && sp.x <= (float)width && sp.y >= 0.0f && sp.y <= (float)height))
          break;
        /* once: the distance along l of what the view shows there, and the point moved to it (one
         * step toward where the ray P + s·l meets the view's surface; more steps oscillate) */
        if (it >= 1) break;
        int qx = min((int)sp.x, width - 1), qy = min((int)sp.y, height - 1);
        ulong kq = keys[(uint)qy * (uint)width + (uint)qx];
        float tq = inf;
        if (kq != ~0UL) {
          float zq = as_float((uint)(kq >> 32));
          float qnx = 2.0f * ((float)qx + 0.5f) / (float)width - 1.0f;
          float qny = 1.0f - 2.0f * ((float)qy + 0.5f) / (float)height;
          float4 Q = inv_vp.s0123 * qnx + inv_vp.s4567 * qny + inv_vp.s89ab * (2.0f * zq - 1.0f) + inv_vp.scdef;
          tq = fmax(dot(Q.xyz / Q.w - P, l), 0.0f);
        }
        if (tq == ts) break;
        ts = tq;
      }
      if (!(ww > 0.0f) || !(sp.x >= 0.0f && sp.x <= (float)width && sp.y >= 0.0f && sp.y <= (float)height))
        continue; /* behind the eye or off the image: unknown, left out */
      float omega = 4.0f * vh / ((float)samples * hd.w); /* 1/(N·pdf(l)), pdf(l) = D(h)(n·h)/(4 v·h) */
      float lod = log2(fmax(px_per_rad * sqrt(omega) * (isfinite(ts) ? ts / (t0 + ts) : 1.0f), 1e-6f));
      acc += g * reflection_trilinear(image, mips, levels, width, height, lod, sp.x, sp.y);
      wsum += g;
    }
    if (wsum > 0.0f) s = acc / wsum;
    float sd = (1.0f - alpha) * (sqrt(1.0f - alpha) + alpha);  /* the dominant direction, as the shading's */
    r = normalize(n + sd * (d - n));
  }
  float4 miss = background;
  if (env_kind != ST_ENV_NONE) {
    float3 dir = r;
    if ((env_kind & ST_ENV_BOX) != 0 && through) {
      float3 bmin, bmax, capture;
      env_box_record(env, kind, env_w, env_h, &bmin, &bmax, &capture);
      dir = env_box_direction(P, r, bmin, bmax, capture);
    }
    float4 m = env_glossy_sample(kind, env, block, env_w, env_h, level, dir);
    if (lt > 0.0f) m = mix(m, env_glossy_sample(kind, env, block, env_w, env_h, level + 1, dir), lt);
    miss = (float4)(m.xyz * env_intensity, 1.0f);
  }
  dst[p] = s + (1.0f - s.w) * miss;
}

/* The unmasked reflection (`--no-stencil`). The mask: pixels whose nearest fragment belongs to the reflector (source triangles
 * [first, first + count)); primitive_of_key maps the key's id to the source triangle. */
__kernel void mirror_stencil(uint pixels, __global const ulong* nearest_key, __global const uint* primitive_of_key,
                             uint first, uint count, __global uchar* stencil) {
  uint p = get_global_id(0);
  if (p >= pixels) return;
  ulong k = nearest_key[p];
  stencil[p] = (k != ~0UL && primitive_of_key[(uint)k] - first < count) ? 1 : 0;
}

/* The unmasked reflection (RenderOptions::stencil false, the opaque method, one bounce): on the
 * mirror's own pixels (`stencil`), reflectivity · reflection + (1 − reflectivity) · the
 * reflector's own colour, the reflection's misses seen by view_miss for the reflected view
 * (inv_vp, eye: its own); elsewhere the reflected geometry also shows wherever it is nearer than
 * the scene's own nearest fragment: the reflections outside the mirror that a stencil prevents. */
__kernel void mirror_blend(uint pixels, int width, int height, __global float4* image,
                           __global const float4* reflected, __global const uchar* stencil,
                           __global const ulong* main_key, __global const ulong* reflected_key, float reflectivity,
                           __global const float* env, uint env_kind, int env_w, int env_h,
                           float env_intensity, float16 inv_vp, float4 eye, float4 plane) {
  uint p = get_global_id(0);
  if (p >= pixels) return;
  if (stencil[p]) {
    float4 refl = reflected_key[p] != ~0UL ? reflected[p]
                                           : view_miss(p, width, height, reflected[p], env, env_kind, env_w,
                                                       env_h, env_intensity, inv_vp, eye, plane);
    image[p] = reflectivity * refl + (1.0f - reflectivity) * image[p];
  } else if (reflected_key[p] < main_key[p]) {
    image[p] = reflected[p];
  }
}
