/* strata — planar mirrors. Every view (the camera's, or a reflected one) renders its mirrors'
 * reflections first, each as a view of its own through the mirror's reflection matrix, clipped by
 * its plane, over the tiles the mirror covers (mirror_tile_mask); reflection_resolve puts what
 * that view saw over what it missed and stores it as the mirror's reflection image, which the
 * shading of the mirror's fragments reads (shade.cl mirror_row). mirror_stencil and mirror_blend
 * are the unmasked reflection (`--no-stencil`, the opaque method only): the reflection
 * blended by nearest keys instead. docs/reflections.md. */
#include "common.cl"
#include "envmap.cl"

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
