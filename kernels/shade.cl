/* strata — local illumination: Phong (ambient, diffuse, specular; directional and point lights,
 * no attenuation) or unlit (the material colour). Two-sided: a back-facing fragment is lit with
 * its normal flipped.
 *
 * Shading works on one tile row at a time: 16 pixel centres of ONE triangle as float16 lanes, so
 * PoCL emits wide SIMD code for the whole illumination model. Rows covered by several triangles
 * are shaded once per distinct triangle (see layer.cl). */
#ifndef STRATA_SHADE_CL
#define STRATA_SHADE_CL
#include "common.cl"
#include "lanes.cl"
#include "envmap.cl"
#include "glossy.cl"
#include "texture.h"

typedef struct {
  __global const StSetupTri* tris;   /* the setup records, and their barycentric planes (same index) */
  __global const StTriPlanes* planes;
  __global const float* positions;   /* 9 floats per key id (DeviceScene: in key-id order) */
  __global const float* normals;     /* 9 floats per key id */
  __global const uint* key_material; /* per key id (setup records carry it): its material */
  __global const StMaterial* materials;
  __global const StLight* lights;
  __global const float* env;         /* the environment map's texels (envmap.cl layout) */
  __global const uint* key_mirror;   /* per key id: its triangle's mirror, or ST_NONE (shared.h) */
  __global const float* mirror_weight;  /* per mirror: its reflection's weight in this view */
  __global const float4* mirror_images; /* per mirror: its reflection, premultiplied */
  __global const float* uvs;         /* 6 floats per key id (s, t per vertex) */
  __global const StTexture* textures;
  __global const uint* texels;       /* every texture's levels (shared.h) */
  StShadeParams params;
} ShadeInputs;

/* Setup record t's barycentric planes. */
inline __global const StTriPlanes* tri_planes(const ShadeInputs* in, __global const StSetupTri* t) {
  return in->planes + (t - in->tris);
}

/* the row functions at 16 lanes (every per-tile kernel) and 8 (raster_exact on 256-bit units) */
#define RW 16
#include "shade_row.inc.cl"
#undef RW
#define RW 8
#include "shade_row.inc.cl"
#undef RW
#endif
