/* strata — stencil-masked planar reflection (the seed's passes): the reflector's visible pixels
 * become a stencil mask, the reflected geometry is rendered where the mask is set (raster.cl,
 * raster_layer with use_stencil), and the reflection is blended over the reflector. */
#include "common.cl"
#include "envmap.cl"

/* The mask: pixels whose nearest fragment belongs to the reflector (source triangles
 * [first, first + count)); primitive_of_key maps the key's id to the source triangle. */
__kernel void mirror_stencil(uint pixels, __global const ulong* nearest_key, __global const uint* primitive_of_key,
                             uint first, uint count, __global uchar* stencil) {
  uint p = get_global_id(0);
  if (p >= pixels) return;
  ulong k = nearest_key[p];
  stencil[p] = (k != ~0UL && primitive_of_key[(uint)k] - first < count) ? 1 : 0;
}

/* What a mirror pixel reflects where the reflected pass found no geometry: with an environment
 * (env_kind not ST_ENV_NONE), the map in the reflected direction of the view ray through the
 * pixel centre, box-projected from the ray's point on the mirror plane when the environment has
 * a box, times its intensity, opaque — what the ray tracer's reflected miss sees; without one,
 * the reflected pass's background. `inv_vp` is the inverse of the camera's view-projection,
 * `plane` the mirror's (n, −n·p). */
inline float4 mirror_miss(uint p, int width, int height, float4 background, __global const float* env,
                          uint env_kind, int env_w, int env_h, float env_intensity, float16 inv_vp, float4 eye,
                          float4 plane) {
  if (env_kind == ST_ENV_NONE) return background;
  int x = (int)(p % (uint)width), y = (int)(p / (uint)width);
  float nx = 2.0f * ((float)x + 0.5f) / (float)width - 1.0f, ny = 1.0f - 2.0f * ((float)y + 0.5f) / (float)height;
  /* column-major: element [c·4 + r] */
  float4 far = inv_vp.s0123 * nx + inv_vp.s4567 * ny + inv_vp.s89ab + inv_vp.scdef;
  float3 d = normalize(far.xyz / far.w - eye.xyz);
  float3 n = plane.xyz;
  float dn = dot(d, n);
  float3 r = d - 2.0f * dn * n;
  int kind = (int)(env_kind & ST_ENV_KIND_MASK);
  if ((env_kind & ST_ENV_BOX) != 0 && dn != 0.0f) {
    float t = -(dot(n, eye.xyz) + plane.w) / dn;
    float3 bmin, bmax, capture;
    env_box_record(env, kind, env_w, env_h, &bmin, &bmax, &capture);
    r = env_box_direction(eye.xyz + t * d, r, bmin, bmax, capture);
  }
  float4 e = env_sample(kind, env, env_w, env_h, r);
  return (float4)(e.xyz * env_intensity, 1.0f);
}

/* Inside the mask: reflectivity · reflection + (1 − reflectivity) · the reflector's own colour.
 * Without the mask (`stenciled` 0, the seed's failure case), the reflected geometry also shows
 * wherever it is nearer than the scene's own nearest fragment: reflections outside the mirror. */
__kernel void mirror_blend(uint pixels, int width, int height, __global float4* image,
                           __global const float4* reflected, __global const uchar* stencil,
                           __global const ulong* main_key, __global const ulong* reflected_key, float reflectivity,
                           uint stenciled, __global const float* env, uint env_kind, int env_w, int env_h,
                           float env_intensity, float16 inv_vp, float4 eye, float4 plane) {
  uint p = get_global_id(0);
  if (p >= pixels) return;
  if (stencil[p]) {
    float4 refl = reflected_key[p] != ~0UL ? reflected[p]
                                           : mirror_miss(p, width, height, reflected[p], env, env_kind, env_w,
                                                         env_h, env_intensity, inv_vp, eye, plane);
    image[p] = reflectivity * refl + (1.0f - reflectivity) * image[p];
  } else if (!stenciled && reflected_key[p] < main_key[p]) {
    image[p] = reflected[p];
  }
}
