/* strata — local illumination of one fragment: Phong (ambient, diffuse, specular; directional
 * and point lights, no attenuation) or unlit. Two-sided: a back-facing fragment is lit with its
 * normal flipped. Returns straight linear RGBA (colour, material alpha). */
#ifndef STRATA_SHADE_CL
#define STRATA_SHADE_CL
#include "common.cl"

typedef struct {
  __global const float* positions;   /* 9 floats per source triangle */
  __global const float* normals;     /* 9 floats per source triangle */
  __global const uint* tri_material;
  __global const StMaterial* materials;
  __global const StLight* lights;
  StShadeParams params;
} ShadeInputs;

/* Perspective-correct source barycentrics at pixel centre (px, py) (docs/rasterization.md §5). */
inline float2 source_barycentrics(__global const StSetupTri* t, float px, float py) {
  float dx = px - t->ox, dy = py - t->oy;
  float iw = (t->w0 + t->wx * dx) + t->wy * dy;
  float uw = (t->u0 + t->ux * dx) + t->uy * dy;
  float vw = (t->v0 + t->vx * dx) + t->vy * dy;
  return (float2)(uw / iw, vw / iw);
}

inline float3 attribute3(__global const float* a, uint prim, float2 uv) {
  __global const float* p = a + 9 * (size_t)prim;
  float3 a0 = (float3)(p[0], p[1], p[2]), a1 = (float3)(p[3], p[4], p[5]), a2 = (float3)(p[6], p[7], p[8]);
  return a0 + uv.x * (a1 - a0) + uv.y * (a2 - a0);
}

inline float3 phong(StMaterial m, float3 P, float3 N, const ShadeInputs* in) {
  float3 base = (float3)(m.r, m.g, m.b);
  float3 eye = (float3)(in->params.eye_x, in->params.eye_y, in->params.eye_z);
  float3 V = normalize(eye - P);
  float3 c = m.ambient * base;
  for (uint i = 0; i < in->params.light_count; ++i) {
    StLight l = in->lights[i];
    float3 lc = (float3)(l.r, l.g, l.b);
    float3 L = l.type == ST_LIGHT_POINT ? normalize((float3)(l.x, l.y, l.z) - P)
                                        : -normalize((float3)(l.x, l.y, l.z));
    float ndl = dot(N, L);
    if (ndl <= 0.0f) continue;
    c += (m.diffuse * ndl) * base * lc;
    if (m.specular > 0.0f) {
      float3 R = 2.0f * ndl * N - L; /* the law of reflection */
      float rv = dot(R, V);
      if (rv > 0.0f) c += (m.specular * native_powr(rv, m.shininess)) * lc; /* pow: 5x slower on PoCL */
    }
  }
  return c;
}

inline float4 shade_fragment(__global const StSetupTri* t, float px, float py, const ShadeInputs* in) {
  StMaterial m = in->materials[in->tri_material[t->prim]];
  float3 c = (float3)(m.r, m.g, m.b);
  if (m.model == ST_MODEL_PHONG) {
    float2 uv = source_barycentrics(t, px, py);
    float3 P = attribute3(in->positions, t->prim, uv);
    float3 N = attribute3(in->normals, t->prim, uv);
    float len = length(N);
    N = len > 0.0f ? N / len : (float3)(0.0f, 0.0f, 1.0f);
    if (t->flags & ST_FLAG_BACK_FACING) N = -N;
    c = phong(m, P, N, in);
  }
  return (float4)(c, m.a);
}
#endif
