/* strata — the shading of one row of RW pixel centres (RW = 16 or 8 lanes), instantiated by
 * shade.cl once per row width: every name X here is X16 or X8 (R_), and each lane is shaded
 * by the same operations at either width, so both give the same bits per pixel. Expects RW. */
#define R_CAT_(a, b) a##b
#define R_CAT(a, b) R_CAT_(a, b)
#define R_(name) R_CAT(name, RW)
#define RF R_CAT(float, RW)
#define RI R_CAT(int, RW)
#define R_AS_INT R_CAT(as_int, RW)
#define R_AS_FLOAT R_CAT(as_float, RW)
#define R_CONV_FLOAT R_CAT(convert_float, RW)
#define R_CONV_INT R_CAT(convert_int, RW)
#define RU R_CAT(uint, RW)
/* the trilinear sample at this width (texture_sample.inc.cl). Its gathers load every lane: every
 * index it computes is within the texture (the wraps see to that, whatever the coordinates), and
 * a vector built from its lanes' loads avoids a store-forwarding stall per gather (lanes written
 * one by one to memory, then read as one vector). */
#if RW == 8
#define R_GATHER(p, i) \
  (p[(i).s0], p[(i).s1], p[(i).s2], p[(i).s3], p[(i).s4], p[(i).s5], p[(i).s6], p[(i).s7])
#else
#define R_GATHER(p, i)                                                                                     \
  (p[(i).s0], p[(i).s1], p[(i).s2], p[(i).s3], p[(i).s4], p[(i).s5], p[(i).s6], p[(i).s7], p[(i).s8], \
   p[(i).s9], p[(i).sa], p[(i).sb], p[(i).sc], p[(i).sd], p[(i).se], p[(i).sf])
#endif
inline RU R_(gather_u)(__global const uint* p, RU i) { return (RU)R_GATHER(p, i); }
inline RF R_(gather_f)(__global const float* p, RU i) { return (RF)R_GATHER(p, i); }
#undef R_GATHER
/* Four consecutive words per lane (a texel pair of a stored row) as four vectors of the lanes:
 * one 16-byte load per lane, then a transpose in registers. */
#ifndef ST_GATHER_U4_8
#define ST_GATHER_U4_8 /* once, for both widths */
/* 4 × 4 transposes of 32-bit words within each 128-bit half: unpack pairs, then pairs of pairs
 * (the shuffles x86 has as single instructions) */
#define R_UNPACK_LO(a, b) (uint8)((a).s0, (b).s0, (a).s1, (b).s1, (a).s4, (b).s4, (a).s5, (b).s5)
#define R_UNPACK_HI(a, b) (uint8)((a).s2, (b).s2, (a).s3, (b).s3, (a).s6, (b).s6, (a).s7, (b).s7)
#define R_PAIRS_LO(a, b) (uint8)((a).s0, (a).s1, (b).s0, (b).s1, (a).s4, (a).s5, (b).s4, (b).s5)
#define R_PAIRS_HI(a, b) (uint8)((a).s2, (a).s3, (b).s2, (b).s3, (a).s6, (a).s7, (b).s6, (b).s7)
__attribute__((always_inline)) inline void gather_u4_8(__global const uint* p, uint8 i, uint8* out) {
  /* lanes k and k + 4 in one vector: words 0 … 3 of lane k, then of lane k + 4 (LLVM 15 still
   * folds the unpacks below into a broadcast and a blend per word: docs/performance.md) */
  uint8 p0 = (uint8)(vload4(0, p + i.s0), vload4(0, p + i.s4)), p1 = (uint8)(vload4(0, p + i.s1), vload4(0, p + i.s5));
  uint8 p2 = (uint8)(vload4(0, p + i.s2), vload4(0, p + i.s6)), p3 = (uint8)(vload4(0, p + i.s3), vload4(0, p + i.s7));
  uint8 t0 = R_UNPACK_LO(p0, p1), t1 = R_UNPACK_HI(p0, p1), t2 = R_UNPACK_LO(p2, p3), t3 = R_UNPACK_HI(p2, p3);
  out[0] = R_PAIRS_LO(t0, t2);
  out[1] = R_PAIRS_HI(t0, t2);
  out[2] = R_PAIRS_LO(t1, t3);
  out[3] = R_PAIRS_HI(t1, t3);
}
#undef R_UNPACK_LO
#undef R_UNPACK_HI
#undef R_PAIRS_LO
#undef R_PAIRS_HI
#endif
#if RW == 16
__attribute__((always_inline)) inline void gather_u4_16(__global const uint* p, uint16 i, uint16* out) {
  uint8 a[4], b[4];
  gather_u4_8(p, i.lo, a);
  gather_u4_8(p, i.hi, b);
  for (int k = 0; k < 4; ++k) out[k] = (uint16)(a[k], b[k]);
}
#endif
#define T_(name) R_(name)
#define T_F RF
#define T_I RI
#define T_U RU
#define T_SEL(c, a, b) select((b), (a), (c))
#define T_FLOOR(x) ST_FLOOR(x)
#define T_FMIN(a, b) fmin(a, b)
#define T_FMAX(a, b) fmax(a, b)
#define T_TO_I(x) R_CONV_INT(x)
#define T_TO_F(x) R_CONV_FLOAT(x)
#define T_AS_U(x) R_CAT(as_uint, RW)(x)
#define T_AS_I(x) R_AS_INT(x)
#define T_AS_F(x) R_AS_FLOAT(x)
#define T_GATHER_U(p, i) R_(gather_u)(p, i)
#define T_GATHER_F(p, i) R_(gather_f)(p, i)
#define T_GATHER_U4(p, i, out) R_(gather_u4_)(p, i, out)
#define T_ANY(c) R_CAT(any_lane, RW)(c) /* lanes.cl: vector ors, not PoCL's lane-by-lane any() */
#define T_ALL(c) R_CAT(all_lanes, RW)(c)
#define T_FIRST(x) ((x).s0)
#define T_SPLAT_U(x) ((RU)(x))
#define T_SPLAT_F(x) ((RF)(x))
#define T_SPLAT_I(x) ((RI)(x))
#include "texture_sample.inc.cl"

/* Straight linear RGBA of RW lanes. */
typedef struct {
  RF r, g, b, a;
} R_(Rgba);

typedef struct {
  RF x, y, z;
} R_(Vec);

inline RF R_(dot)(R_(Vec) a, R_(Vec) b) { return (a.x * b.x + a.y * b.y) + a.z * b.z; }

/* x^y for RW lanes of x in (0, 1] and y >= 0 (the specular term): 2^(y·log2 x) in vector
 * arithmetic only. PoCL evaluates powr, native_powr, exp2 and log2 of a vector one lane at a
 * time; this keeps the row in SIMD registers (the demo scene's frame: 28 -> 10 ms). log2 from the
 * exponent bits and an atanh series on the mantissa folded into [√½, √2) (|s| ≤ 0.172, terms to
 * s^9: error ~4e-9); 2^t from rint and a degree-7 Taylor polynomial on [-½, ½] (~1.4e-8).
 * Relative error ~1e-7, about that of a float powr; below 2^-126 the result is 0. */
inline RF R_(pow_unit)(RF x, float y) {
  RI bits = R_AS_INT(x);
  RI e = ((bits >> 23) & 0xFF) - 127;
  RF m = R_AS_FLOAT((bits & 0x007FFFFF) | 0x3F800000); /* [1, 2) */
  RI big = isgreater(m, 1.41421356f);
  m = select(m, m * 0.5f, big);
  e += big & 1;
  RF s = (m - 1.0f) / (m + 1.0f), s2 = s * s;
  /* ln m = 2 atanh s = 2 (s + s³/3 + s⁵/5 + s⁷/7 + s⁹/9) */
  RF ln_m = 2.0f * s * (1.0f + s2 * (1.0f / 3 + s2 * (1.0f / 5 + s2 * (1.0f / 7 + s2 * (1.0f / 9)))));
  RF t = y * (R_CONV_FLOAT(e) + ln_m * 1.44269504f); /* y · log2 x, ≤ 0 */
  t = fmax(t, -126.0f);
  RF k = ST_RINT(t), f = (t - k) * 0.693147181f; /* 2^t = 2^k e^f, |f| ≤ ln2 / 2 */
  RF p = 1.0f + f * (1.0f + f * (1.0f / 2 + f * (1.0f / 6 + f * (1.0f / 24 + f * (1.0f / 120 +
              f * (1.0f / 720 + f * (1.0f / 5040)))))));
  RF scale = R_AS_FLOAT((R_CONV_INT(k) + 127) << 23);
  return select(p * scale, (RF)0.0f, isless(t, -125.5f));
}

/* x^n for RW lanes of x in (0, 1] and a whole exponent n (a material's shininess, the same for
 * every lane): square-and-multiply, one multiply per bit of n and one per set bit after the
 * lowest (x^48: six). Relative error under n·2^-24 (each product rounds once, and squaring doubles
 * the error before it), so under 3·10⁻⁶ for n ≤ 48, far below what 8 bits show. Lanes whose power
 * falls below 2^-126 give 0 (as pow_unit), and are computed from 1, so no product is ever a
 * subnormal (a microcode assist per operation on some CPUs). */
__attribute__((always_inline)) inline RF R_(pow_whole)(RF x, uint n, float lowest) {
  RI under = isless(x, lowest); /* x^n < 2^-126 */
  RF p = select(x, (RF)1.0f, under), r = (RF)1.0f;
  for (;;) {
    if (n & 1u) r *= p;
    n >>= 1;
    if (n == 0u) break;
    p *= p;
  }
  return select(r, (RF)0.0f, under);
}

/* x^y for RW lanes of x in (0, 1] (the specular term): pow_whole for a whole y up to 4096 (every
 * shininess a scene writes by hand), pow_unit otherwise. pow_whole's bound 2^(-126/n) is the
 * line between the powers of two around it (one conversion, not a scalar exp2 of some hundred
 * cycles a call): 2^t is convex, so the line lies above it, and a lane at or above it cannot
 * reach a subnormal; the lanes just under it that give 0 have powers below 2^-120. Always inlined:
 * out of line its vectors went through memory. */
__attribute__((always_inline)) inline RF R_(pow_specular)(RF x, float y) {
  if (y >= 1.0f && y <= 4096.0f && y == ST_FLOOR(y)) {
    const uint n = (uint)y;
    const float t = 127.0f - 126.0f / (float)n; /* the bound's biased exponent, in (1, 127) */
    const float line = as_float((int)(t * 8388608.0f)); /* 2^⌊t⌋·(1 + frac t), ≥ 2^(t - 127) */
    return R_(pow_whole)(x, n, line);
  }
  return R_(pow_unit)(x, y);
}

inline R_(Vec) R_(normalize)(R_(Vec) v) {
  RF len = sqrt(R_(dot)(v, v));
  RF inv = select((RF)0.0f, 1.0f / len, isgreater(len, 0.0f));
  R_(Vec) r = {v.x * inv, v.y * inv, v.z * inv};
  return r;
}

/* a0 + u·(a1 − a0) + v·(a2 − a0) for key id `key`'s vertex attribute `a` (in key-id order). */
inline R_(Vec) R_(attribute)(__global const float* a, uint key, RF u, RF v) {
  __global const float* p = a + 9 * (size_t)key;
  R_(Vec) r;
  r.x = (p[0] + u * (p[3] - p[0])) + v * (p[6] - p[0]);
  r.y = (p[1] + u * (p[4] - p[1])) + v * (p[7] - p[1]);
  r.z = (p[2] + u * (p[5] - p[2])) + v * (p[8] - p[2]);
  return r;
}

/* Perspective-correct source barycentrics at the pixel centres (px[lane], py[lane])
 * (docs/rasterization.md §5), and the 1/w they were divided by. */
inline void R_(source_uvw)(__global const StSetupTri* t, __global const StTriPlanes* p, RF px, RF py, RF* u, RF* v,
                           RF* iw) {
  RF dx = px - t->ox;
  RF dy = py - t->oy;
  *iw = (p->w0 + p->wx * dx) + p->wy * dy;
  *u = ((p->u0 + p->ux * dx) + p->uy * dy) / *iw;
  *v = ((p->v0 + p->vx * dx) + p->vy * dy) / *iw;
}

inline void R_(source_uv)(__global const StSetupTri* t, __global const StTriPlanes* p, RF px, RF py, RF* u, RF* v) {
  RF iw;
  R_(source_uvw)(t, p, px, py, u, v, &iw);
}

/* Texture `texture`'s straight linear RGBA at the pixel centres (px[lane], py[lane]) of triangle
 * t: its texture coordinates interpolated perspective-correct, their derivatives along x and y
 * from the barycentric planes (u = U/W: du/dx = (U_x − u·W_x)/W), then texture_sample.inc.cl's
 * trilinear sample in vector lanes (its texel loads are one per lane). */
inline R_(Rgba) R_(texel_points)(__global const StSetupTri* t, uint texture, RF px, RF py, const ShadeInputs* in) {
  RF u, v, iw;
  __global const StTriPlanes* p = tri_planes(in, t);
  R_(source_uvw)(t, p, px, py, &u, &v, &iw);
  RF dudx = (p->ux - u * p->wx) / iw, dudy = (p->uy - u * p->wy) / iw;
  RF dvdx = (p->vx - v * p->wx) / iw, dvdy = (p->vy - v * p->wy) / iw;
  __global const float* q = in->uvs + 6 * (size_t)key_id_of(t);
  float s1 = q[2] - q[0], s2 = q[4] - q[0], t1 = q[3] - q[1], t2 = q[5] - q[1];
  RF s = (q[0] + u * s1) + v * s2, tt = (q[1] + u * t1) + v * t2;
  RF dsdx = dudx * s1 + dvdx * s2, dtdx = dudx * t1 + dvdx * t2;
  RF dsdy = dudy * s1 + dvdy * s2, dtdy = dudy * t1 + dvdy * t2;
  RF c[4];
  R_(st_texture_sample)(in->textures + texture, in->texels, s, tt, dsdx, dtdx, dsdy, dtdy, c);
  R_(Rgba) out = {c[0], c[1], c[2], c[3]};
  return out;
}

/* A material's base colour and alpha at the lanes: its own times its texture's texel, then its
 * alpha test (alpha 1 where alpha >= the cut-off, else 0). */
inline R_(Rgba) R_(base_points)(__global const StSetupTri* t, const StMaterial* m, RF px, RF py,
                                const ShadeInputs* in) {
  R_(Rgba) b = {(RF)m->r, (RF)m->g, (RF)m->b, (RF)m->a};
  if (m->texture != ST_NONE) {
    R_(Rgba) x = R_(texel_points)(t, m->texture, px, py, in);
    b.r *= x.r;
    b.g *= x.g;
    b.b *= x.b;
    b.a *= x.a;
  }
  if (m->alpha_cutoff >= 0.0f) b.a = select((RF)0.0f, (RF)1.0f, isgreaterequal(b.a, m->alpha_cutoff));
  return b;
}

/* The same along one row (py for every lane). */
inline void R_(source_uv_row)(__global const StSetupTri* t, __global const StTriPlanes* p, RF px, float py, RF* u,
                              RF* v) {
  R_(source_uv)(t, p, px, (RF)py, u, v);
}

/* A mirror's fragments in a view that renders its reflection R (premultiplied, over the
 * environment or the background where it sees nothing; rendered before this view and read at the
 * same pixels) take k·R.rgb + (1 − k)·c as their straight colour, c their own shaded colour and k
 * the mirror's weight here, and keep their own alpha: docs/reflections.md. Any other fragment, or
 * a mirror whose reflection this view does not render (k = 0), keeps `own`. */
inline R_(Rgba) R_(mirror_row)(__global const StSetupTri* t, RF px, float py, const ShadeInputs* in, R_(Rgba) own) {
  uint mi = in->key_mirror[key_id_of(t)];
  if (mi == ST_NONE) return own;
  float k = in->mirror_weight[mi];
  if (!(k > 0.0f)) return own;
  int w = in->params.image_width, y = (int)py, x0 = (int)((float*)&px)[0];
  __global const float4* row = in->mirror_images + (size_t)mi * (size_t)w * (size_t)in->params.image_height +
                               (size_t)y * (size_t)w;
  RF rr, rg, rb;
  for (int i = 0; i < RW; ++i) {
    float4 r = row[min(x0 + i, w - 1)]; /* lanes past the image's edge are never written */
    ((float*)&rr)[i] = r.x;
    ((float*)&rg)[i] = r.y;
    ((float*)&rb)[i] = r.z;
  }
  own.r = k * rr + (1.0f - k) * own.r;
  own.g = k * rg + (1.0f - k) * own.g;
  own.b = k * rb + (1.0f - k) * own.b;
  return own;
}

/* Box projection (parallax correction) of lookup directions r from points P: the direction from
 * the map's capture point towards where the reflected ray from P leaves the box (envmap.cl
 * env_box_direction); without a box r stays. */
inline void R_(environment_box_directions)(const ShadeInputs* in, R_(Vec) P, RF* rx, RF* ry, RF* rz) {
  int kind = (int)(in->params.env_kind & ST_ENV_KIND_MASK);
  int w = in->params.env_width, h = in->params.env_height;
  bool box = (in->params.env_kind & ST_ENV_BOX) != 0;
  float3 bmin = (float3)(0.0f), bmax = (float3)(0.0f), capture = (float3)(0.0f);
  if (box) env_box_record(in->env, kind, w, h, &bmin, &bmax, &capture);
  if (box) { /* the lookup directions, box-projected from each lane's point */
    for (int i = 0; i < RW; ++i) {
      float3 d = env_box_direction((float3)(((float*)&P.x)[i], ((float*)&P.y)[i], ((float*)&P.z)[i]),
                                   (float3)(((float*)rx)[i], ((float*)ry)[i], ((float*)rz)[i]), bmin, bmax, capture);
      ((float*)rx)[i] = d.x;
      ((float*)ry)[i] = d.y;
      ((float*)rz)[i] = d.z;
    }
  }
}

/* Environment mapping of a lit colour (cr, cg, cb) at points P with unit normals N and unit
 * directions V towards the eye: (1 − k)·colour + k·intensity·env(r). */
inline void R_(environment_row)(const ShadeInputs* in, float k, R_(Vec) P, R_(Vec) N, R_(Vec) V, RF* cr, RF* cg,
                                RF* cb) {
  /* environment mapping: the reflection vector r = 2 (N·V) N − V indexes the map */
  RF ndv = R_(dot)(N, V);
  RF rx = 2.0f * ndv * N.x - V.x, ry = 2.0f * ndv * N.y - V.y, rz = 2.0f * ndv * N.z - V.z;
  R_(environment_box_directions)(in, P, &rx, &ry, &rz);
  int kind = (int)(in->params.env_kind & ST_ENV_KIND_MASK);
  int w = in->params.env_width, h = in->params.env_height;
  RF er, eg, eb;
  for (int i = 0; i < RW; ++i) {
    float4 e = env_sample(kind, in->env, w, h, (float3)(((float*)&rx)[i], ((float*)&ry)[i], ((float*)&rz)[i]));
    ((float*)&er)[i] = e.x;
    ((float*)&eg)[i] = e.y;
    ((float*)&eb)[i] = e.z;
  }
  float ke = k * in->params.env_intensity;
  *cr = (1.0f - k) * *cr + ke * er;
  *cg = (1.0f - k) * *cg + ke * eg;
  *cb = (1.0f - k) * *cb + ke * eb;
}

/* Glossy environment mapping (a material with roughness > 0 or an F0; docs/reflections.md,
 * "Glossy reflections"): the GGX-prefiltered map at the material's roughness, linear between the
 * two nearest roughness levels of the chain (glossy.cl), and the reflected weight K per channel:
 * k, or with an F0 k·(F0·A + B), (A, B) the split-sum table's at (n·v, roughness) — Schlick's
 * A = 1 − (1 − n·v)⁵, B = (1 − n·v)⁵ at roughness 0. The colour becomes (1 − K)·colour +
 * K·intensity·env. Without the chain (no material of the scene had roughness > 0 when the map
 * was uploaded) the map itself is read. A rough material looks up the lobe's dominant direction,
 * not r. */
inline void R_(glossy_environment_row)(const ShadeInputs* in, const StMaterial* m, R_(Vec) P, R_(Vec) N, R_(Vec) V,
                                       RF* cr, RF* cg, RF* cb) {
  /* the lobe's dominant direction: r = 2 (N·V) N − V drawn towards N as the lobe widens (the
   * split sum's n = v = r lobe is centred on r; GGX's real lobe leans to the normal), s =
   * (1 − α)(√(1 − α) + α) (Lagarde and de Rousiers 2014) */
  RF ndv = R_(dot)(N, V);
  R_(Vec) r = {2.0f * ndv * N.x - V.x, 2.0f * ndv * N.y - V.y, 2.0f * ndv * N.z - V.z};
  if (m->roughness > 0.0f) {
    float a = m->roughness * m->roughness, sd = (1.0f - a) * (sqrt(1.0f - a) + a);
    R_(Vec) d = {N.x + sd * (r.x - N.x), N.y + sd * (r.y - N.y), N.z + sd * (r.z - N.z)};
    r = R_(normalize)(d);
  }
  RF rx = r.x, ry = r.y, rz = r.z;
  R_(environment_box_directions)(in, P, &rx, &ry, &rz);
  uint ek = in->params.env_kind;
  int kind = (int)(ek & ST_ENV_KIND_MASK);
  int w = in->params.env_width, h = in->params.env_height;
  __global const float* block = env_glossy_block(in->env, ek, w, h);
  bool chain = (ek & ST_ENV_GLOSSY) != 0 && m->roughness > 0.0f;
  int level = 0;
  float t = 0.0f;
  if (chain) {
    int levels = (int)env_glossy_levels(block);
    float x = fmin(m->roughness, 1.0f) * (float)(levels - 1);
    level = min((int)x, levels - 1);
    t = level + 1 < levels ? x - (float)level : 0.0f;
  }
  RF er, eg, eb;
  for (int i = 0; i < RW; ++i) {
    float3 d = (float3)(((float*)&rx)[i], ((float*)&ry)[i], ((float*)&rz)[i]);
    float4 e = env_glossy_sample(kind, in->env, block, w, h, level, d);
    if (t > 0.0f) e = mix(e, env_glossy_sample(kind, in->env, block, w, h, level + 1, d), t);
    ((float*)&er)[i] = e.x;
    ((float*)&eg)[i] = e.y;
    ((float*)&eb)[i] = e.z;
  }
  float k = m->reflectivity;
  RF kr = (RF)k, kg = (RF)k, kb = (RF)k;
  if (m->f0_r >= 0.0f) {
    RF nv = clamp(R_(dot)(N, V), 0.0f, 1.0f);
    RF a, b;
    if (chain) {
      for (int i = 0; i < RW; ++i) {
        float2 ab = env_split_sum(block, ((float*)&nv)[i], m->roughness);
        ((float*)&a)[i] = ab.x;
        ((float*)&b)[i] = ab.y;
      }
    } else {
      RF c = 1.0f - nv, c2 = c * c;
      b = c2 * c2 * c;
      a = 1.0f - b;
    }
    kr = k * (m->f0_r * a + b);
    kg = k * (m->f0_g * a + b);
    kb = k * (m->f0_b * a + b);
  }
  float in_e = in->params.env_intensity;
  *cr = (1.0f - kr) * *cr + (kr * in_e) * er;
  *cg = (1.0f - kg) * *cg + (kg * in_e) * eg;
  *cb = (1.0f - kb) * *cb + (kb * in_e) * eb;
}

/* Triangle t's own colour at the pixel centres (px[lane], py[lane]): shade_row without a mirror's
 * reflection. Lanes outside the triangle get values too (finite: the barycentrics extrapolate,
 * and a texture's wraps keep every texel index inside it); callers select the covered ones. */
inline R_(Rgba) R_(shade_points)(__global const StSetupTri* t, RF px, RF py, const ShadeInputs* in) {
  px = px + in->params.shade_dx; /* multisample shading: the pixel's centre (+0: the same bits) */
  py = py + in->params.shade_dy;
  StMaterial m = in->materials[in->key_material[key_id_of(t)]];
  R_(Rgba) out = R_(base_points)(t, &m, px, py, in);
  if (m.model != ST_MODEL_PHONG) return out;
  const RF br = out.r, bg = out.g, bb = out.b;
  RF u, v;
  R_(source_uv)(t, tri_planes(in, t), px, py, &u, &v);
  R_(Vec) P = R_(attribute)(in->positions, key_id_of(t), u, v);
  R_(Vec) N = R_(normalize)(R_(attribute)(in->normals, key_id_of(t), u, v));
  if (flags_of(t) & ST_FLAG_BACK_FACING) {
    N.x = -N.x;
    N.y = -N.y;
    N.z = -N.z;
  }
  R_(Vec) toeye = {in->params.eye_x - P.x, in->params.eye_y - P.y, in->params.eye_z - P.z};
  R_(Vec) V = R_(normalize)(toeye);
  RF cr = m.ambient * br, cg = m.ambient * bg, cb = m.ambient * bb;
  for (uint i = 0; i < in->params.light_count; ++i) {
    StLight l = in->lights[i];
    R_(Vec) L;
    if (l.type == ST_LIGHT_POINT) {
      R_(Vec) d = {l.x - P.x, l.y - P.y, l.z - P.z};
      L = R_(normalize)(d);
    } else {
      float3 dir = -normalize((float3)(l.x, l.y, l.z));
      L.x = (RF)dir.x;
      L.y = (RF)dir.y;
      L.z = (RF)dir.z;
    }
    RF ndl = R_(dot)(N, L);
    RI lit = isgreater(ndl, 0.0f);
    RF diff = select((RF)0.0f, m.diffuse * ndl, lit);
    RF spec = (RF)0.0f;
    if (m.specular > 0.0f) {
      /* the law of reflection: R = 2 (N·L) N − L */
      R_(Vec) R = {2.0f * ndl * N.x - L.x, 2.0f * ndl * N.y - L.y, 2.0f * ndl * N.z - L.z};
      RF rv = R_(dot)(R, V);
      RI hit = lit & isgreater(rv, 0.0f);
      /* rv in (0, 1] where it counts (R and V are unit vectors) */
      spec = select((RF)0.0f, m.specular * R_(pow_specular)(fmin(select((RF)1.0f, rv, hit), 1.0f), m.shininess),
                    hit);
    }
    cr += (diff * br + spec) * l.r;
    cg += (diff * bg + spec) * l.g;
    cb += (diff * bb + spec) * l.b;
  }
  if (m.reflectivity > 0.0f && in->params.env_kind != ST_ENV_NONE) {
    if (m.roughness > 0.0f || m.f0_r >= 0.0f) R_(glossy_environment_row)(in, &m, P, N, V, &cr, &cg, &cb);
    else R_(environment_row)(in, m.reflectivity, P, N, V, &cr, &cg, &cb);
  }
  out.r = cr;
  out.g = cg;
  out.b = cb;
  return out;
}

/* Shades triangle t at the pixel centres (px[lane], py), a mirror with its reflection. */
inline R_(Rgba) R_(shade_row)(__global const StSetupTri* t, RF px, float py, const ShadeInputs* in) {
  return R_(mirror_row)(t, px, py, in, R_(shade_points)(t, px, (RF)py, in));
}

#undef R_CAT_
#undef R_CAT
#undef R_
#undef RF
#undef RI
#undef R_AS_INT
#undef R_AS_FLOAT
#undef R_CONV_FLOAT
#undef R_CONV_INT
#undef RU
