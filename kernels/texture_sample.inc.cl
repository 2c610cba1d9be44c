/* strata — the trilinear texture sample (docs/textures.md), written once for any lane count: the
 * kernels instantiate it at their row widths (8 and 16 lanes of OpenCL vectors, shade_row.inc.cl),
 * the host at one lane (texture.h, for the ray tracer). Every lane takes the same operations at
 * every width, so a lane's bits do not depend on the width or on the caller; contraction into
 * fused multiply-adds is off (the kernels: the pragma; the host: -ffp-contract=off).
 *
 * The includer defines T_(name) (the name at this width), the types T_F, T_I, T_U (float, int,
 * uint lanes), T_SEL(cond, if_true, if_false) for a comparison's result, T_FLOOR, T_FMIN, T_FMAX,
 * T_TO_I (float -> int, truncating), T_TO_F (int -> float), T_AS_U, T_AS_I, T_AS_F (bit casts),
 * T_GATHER_U(ptr, index lanes) and T_GATHER_F(…) (a load per lane), T_GATHER_U4(ptr, index lanes, out)
 * (four consecutive words per lane: out[k] holds word k of every lane), T_FIRST (lane 0), T_ALL (whether
 * every lane of a comparison holds), T_SPLAT_U, T_ANY (whether any lane of a comparison holds), T_SPLAT_F/I (a scalar in every
 * lane), ST_GLOBAL and ST_FP_CONTRACT_OFF; the T_ macros are undefined at the end. */

/* A coordinate wrapped by `mode` (repeat: its fraction; mirrored repeat: folded into [0, 1] over a
 * period of 2; clamp: into [-1, 2], beyond which only the edge texel counts). Both levels of a
 * trilinear sample take the same wrapped coordinate. */
inline T_F T_(st_wrap)(T_F c, st_u32 mode) {
  ST_FP_CONTRACT_OFF
  c = T_FMIN(T_FMAX(c, T_SPLAT_F(-16777216.0f)), T_SPLAT_F(16777216.0f)); /* NaN becomes the lower bound */
  if (mode == ST_TEX_WRAP_REPEAT) {
    c = c - T_FLOOR(c);
  } else if (mode == ST_TEX_WRAP_MIRROR) {
    c = c - 2.0f * T_FLOOR(c * 0.5f); /* [0, 2) */
    c = T_SEL(c > 1.0f, 2.0f - c, c);
  } else {
    c = T_FMIN(T_FMAX(c, T_SPLAT_F(-1.0f)), T_SPLAT_F(2.0f));
  }
  return c;
}

/* One axis of a bilinear lookup at wrapped coordinate c on a level of n texels: the stored index a
 * of the first of its two texels (the second is a + 1) and the weight f of the second. The texel
 * index i is clamped to [-1, n - 1], and a = i + 1 counts from the level's border. The border
 * (shared.h) holds past each edge the texel across it (repeat) or the edge texel itself (clamp,
 * mirror), so the two texels read are OpenGL's wrap of the indices i and i + 1 without a
 * comparison per texel (a clamped index past the border stands for the edge texel, which the
 * border repeats). */
inline void T_(st_axis)(T_F c, T_I n, T_I* a, T_F* f) {
  ST_FP_CONTRACT_OFF
  T_F x = c * T_TO_F(n) - 0.5f; /* texel space, centres at half-integers */
  T_F x0 = T_FLOOR(x);
  *f = x - x0;
  T_I i = T_TO_I(x0); /* repeat, mirror: in [-1, n - 1] already */
  *a = T_SEL(i < -1, T_SPLAT_I(-1), T_SEL(i > n - 1, n - 1, i)) + 1;
}

/* log2 x for finite x > 0 (the level of detail): the exponent, and ln of the mantissa folded into
 * [√½, √2) as 2·atanh s, s = (m − 1)/(m + 1), to s^7 (|s| ≤ 0.172: error below 1e-6). */
inline T_F T_(st_log2)(T_F x) {
  ST_FP_CONTRACT_OFF
  T_U bits = T_AS_U(x);
  T_I e = T_AS_I((bits >> 23) & 0xFFu) - 127;
  T_F m = T_AS_F((bits & 0x007FFFFFu) | 0x3F800000u);
  T_I big = m > 1.41421356f;
  m = T_SEL(big, m * 0.5f, m);
  e = T_SEL(big, e + 1, e);
  T_F s = (m - 1.0f) / (m + 1.0f), s2 = s * s;
  T_F ln_m = 2.0f * s * (1.0f + s2 * (1.0f / 3 + s2 * (1.0f / 5 + s2 * (1.0f / 7))));
  return T_TO_F(e) + ln_m * 1.44269504f;
}

/* One level per lane (`level`, below tx->levels): the bilinear sample at (s, t), straight linear
 * RGBA. Texels are linear 16-bit unsigned normalized RGBA (decoded from sRGB on upload), so a
 * texel is two 32-bit words and its channels four conversions: no decode table to gather from.
 * A level is stored with its border, so the two texels of a row are adjacent: one load of four
 * words per row and lane. */
inline void T_(st_bilinear)(const ST_GLOBAL StTexture* tx, const ST_GLOBAL st_u32* texels, T_I level, T_F s, T_F t,
                            T_F* out) {
  ST_FP_CONTRACT_OFF
  T_I w = T_SPLAT_I(tx->width) >> level, h = T_SPLAT_I(tx->height) >> level;
  w = T_SEL(w < 1, T_SPLAT_I(1), w);
  h = T_SEL(h < 1, T_SPLAT_I(1), h);
  T_I xa, ya;
  T_F fx, fy;
  T_(st_axis)(s, w, &xa, &fx);
  T_(st_axis)(t, h, &ya, &fy);
  T_U pitch = T_AS_U(w + 2); /* texels a stored row */
  const st_i32 l0 = T_FIRST(level); /* one level in every lane (the common case): no gather */
  T_U first = T_ALL(level == l0) ? T_SPLAT_U(tx->offset[l0]) : T_GATHER_U(tx->offset, T_AS_U(level));
  T_U ra = first + T_AS_U(ya) * pitch + T_AS_U(xa);
  T_U q[8]; /* per texel k = 0 … 3: words r | g << 16 and b | a << 16 */
  T_GATHER_U4(texels, 2u * ra, q);
  T_GATHER_U4(texels, 2u * (ra + pitch), q + 4);
  T_F wq[4];
  wq[0] = (1.0f - fx) * (1.0f - fy);
  wq[1] = fx * (1.0f - fy);
  wq[2] = (1.0f - fx) * fy;
  wq[3] = fx * fy;
  /* texel by texel, in the order 0 … 3 (written out: the words stay in registers) */
  T_F r = T_SPLAT_F(0.0f), g = T_SPLAT_F(0.0f), b = T_SPLAT_F(0.0f), a = T_SPLAT_F(0.0f);
#define ST_TEXEL(lo, hi, wk)                                             \
  r = r + (wk) * (T_TO_F(T_AS_I((lo) & 0xFFFFu)) * (1.0f / 65535)); \
  g = g + (wk) * (T_TO_F(T_AS_I((lo) >> 16)) * (1.0f / 65535));     \
  b = b + (wk) * (T_TO_F(T_AS_I((hi) & 0xFFFFu)) * (1.0f / 65535)); \
  a = a + (wk) * (T_TO_F(T_AS_I((hi) >> 16)) * (1.0f / 65535));
  ST_TEXEL(q[0], q[1], wq[0])
  ST_TEXEL(q[2], q[3], wq[1])
  ST_TEXEL(q[4], q[5], wq[2])
  ST_TEXEL(q[6], q[7], wq[3])
#undef ST_TEXEL
  out[0] = r;
  out[1] = g;
  out[2] = b;
  out[3] = a;
}

/* Trilinear sample of texture tx at (s, t) whose derivatives along the image's x and y are
 * (dsdx, dtdx) and (dsdy, dtdy): the level of detail is λ = log2 ρ with ρ the longer of the two
 * derivative vectors in level-0 texels (OpenGL's scale factor), clamped to [0, levels − 1];
 * below 0 (magnified) level 0 alone. Straight linear RGBA into out; non-finite inputs give
 * finite texel values. */
inline void T_(st_texture_sample)(const ST_GLOBAL StTexture* tx, const ST_GLOBAL st_u32* texels, T_F s, T_F t,
                                  T_F dsdx, T_F dtdx, T_F dsdy, T_F dtdy, T_F* out) {
  ST_FP_CONTRACT_OFF
  const float w = (float)tx->width, h = (float)tx->height;
  T_F ax = dsdx * w, ay = dtdx * h, bx = dsdy * w, by = dtdy * h;
  T_F r2 = T_FMAX(ax * ax + ay * ay, bx * bx + by * by);
  const float top = (float)(tx->levels - 1);
  /* magnified (or NaN): 0; beyond the float range: the top level */
  T_F lambda = T_SEL(r2 > 1.0f, T_SEL(r2 <= 3.0e38f, 0.5f * T_(st_log2)(T_FMAX(r2, T_SPLAT_F(1.0f))), T_SPLAT_F(top)),
                     T_SPLAT_F(0.0f));
  lambda = T_FMIN(lambda, T_SPLAT_F(top));
  T_I l0 = T_TO_I(lambda);
  T_F f = lambda - T_TO_F(l0);
  T_I l1 = T_SEL(f > 0.0f, l0 + 1, l0); /* within the chain: f > 0 only below the top */
  s = T_(st_wrap)(s, tx->flags & 3u);
  t = T_(st_wrap)(t, (tx->flags >> 2) & 3u);
  T_(st_bilinear)(tx, texels, l0, s, t, out);
  T_I minified = f > 0.0f;
  if (T_ANY(minified)) { /* a lane with f = 0 keeps its bits: out + 0·(o1 − out) = out */
    T_F o1[4];
    T_(st_bilinear)(tx, texels, l1, s, t, o1);
    for (int c = 0; c < 4; ++c) out[c] = out[c] + f * (o1[c] - out[c]);
  }
}

/* the includer's parameters end here */
#undef T_
#undef T_F
#undef T_I
#undef T_U
#undef T_SEL
#undef T_FLOOR
#undef T_FMIN
#undef T_FMAX
#undef T_TO_I
#undef T_TO_F
#undef T_AS_U
#undef T_AS_I
#undef T_AS_F
#undef T_GATHER_U
#undef T_GATHER_F
#undef T_GATHER_U4
#undef T_ANY
#undef T_ALL
#undef T_FIRST
#undef T_SPLAT_U
#undef T_SPLAT_F
#undef T_SPLAT_I
