/* strata — mboit, moment-based order-independent transparency (Münstermann, Krumpen, Klein &
 * Peters 2018), in one kernel of two walks over each tile's bin, float32 throughout:
 *
 *   1. per pixel, the zeroth moment b0 = Σ a (the total absorbance, −ln of the transmittance
 *      behind everything) and the absorbance-weighted moments of the warped depth: power moments
 *      b_k = Σ a·z^k (k = 1..4 or 1..8), or trigonometric ones b_k = Σ a·e^{ikφ} (k = 1..3);
 *   2. per fragment, the transmittance in front of it, T = exp(−b0·F(z)), where F(z) is the share
 *      of the absorbance in front of z that the moments bound (below); Σ T·C and Σ T·α accumulate;
 *   3. the resolve: colour = (1 − e^{−b0})·Σ T·C / Σ T·α, over the background times e^{−b0}.
 *
 * F(z): the moments are normalized (b_k / b0), biased towards those of a fixed distribution
 * ((1 − β)·b + β·b*, which keeps their Hankel or Toeplitz matrix B positive definite in float32),
 * and given the one distribution of n + 1 points that has them and a point at z (the canonical
 * representation: z and the roots of the kernel polynomial K(z, x) = v(x)ᴴ B⁻¹ v(z), each point
 * x_i weighing 1 / K(x_i, x_i)). Then F = η·w_z + Σ w_i over the points in front of z: between the
 * lower bound (η = 0) and the upper (η = 1) on the absorbance in front, η the overestimation.
 *
 * The first walk reads only alphas, the second shades through the one path every method does;
 * the moments and, after the first walk, their matrix's factors (mb_factor, once per pixel, not
 * per fragment) are private to the tile's work-item (9 + 16 floats a pixel at most), so nothing
 * but the image is stored on the device. */
#include "tile.cl"

#define MB_MAX 9              /* b0 and up to 8 more moments */
#define MB_ROOT_BOUND 4.0f    /* a root beyond ±4 is put there: its weight is ~0, its side is kept */
#define MB_D_MIN 1e-9f        /* the smallest pivot of the factorization: no division by 0 */
#define MB_WRAP 0.314159265f  /* trig3: the wrapping zone (π/10) left empty between far and near */

/* ln x for 16 lanes of normal positive x, and e^x for x ≤ 0, in vector arithmetic: PoCL evaluates
 * log and exp of a vector one lane at a time, and a fragment needs three of them (as
 * shade_row.inc.cl's pow_unit: the exponent bits and an atanh series on the mantissa folded into
 * [√½, √2), error ~4e-9; 2^t from rint and a degree-7 Taylor polynomial, ~1.4e-8 relative; below
 * 2^-126 the exponential is held at 2^-126). */
inline float16 mb_log(float16 x) {
  int16 bits = as_int16(x);
  int16 e = ((bits >> 23) & 0xFF) - 127;
  float16 m = as_float16((bits & 0x007FFFFF) | 0x3F800000); /* [1, 2) */
  int16 big = isgreater(m, (float16)1.41421356f);
  m = select(m, m * 0.5f, big);
  e -= big; /* true: -1 */
  float16 s = (m - 1.0f) / (m + 1.0f), s2 = s * s;
  float16 ln_m = 2.0f * s * (1.0f + s2 * (1.0f / 3 + s2 * (1.0f / 5 + s2 * (1.0f / 7 + s2 * (1.0f / 9)))));
  return convert_float16(e) * 0.693147181f + ln_m;
}
inline float16 mb_exp(float16 x) {
  float16 t = fmax(x * 1.44269504f, -126.0f); /* ≤ 0 */
  float16 k = ST_RINT(t), f = (t - k) * 0.693147181f;
  float16 p = 1.0f + f * (1.0f + f * (1.0f / 2 + f * (1.0f / 6 + f * (1.0f / 24 + f * (1.0f / 120 +
              f * (1.0f / 720 + f * (1.0f / 5040)))))));
  return p * as_float16((convert_int16(k) + 127) << 23);
}

/* e^x for |x| ≤ 87 (the same polynomial, both signs): cube roots below. */
inline float16 mb_exp_signed(float16 x) {
  float16 t = clamp(x * 1.44269504f, -126.0f, 126.0f);
  float16 k = ST_RINT(t), f = (t - k) * 0.693147181f;
  float16 p = 1.0f + f * (1.0f + f * (1.0f / 2 + f * (1.0f / 6 + f * (1.0f / 24 + f * (1.0f / 120 +
              f * (1.0f / 720 + f * (1.0f / 5040)))))));
  return p * as_float16((convert_int16(k) + 127) << 23);
}

/* The trigonometry of the moments' solve in vector arithmetic as well (PoCL evaluates acos, cos,
 * sin, atan2 and cbrt of a vector one lane at a time: they were 40% of trig3's frame):
 * - acos on [−1, 1]: Abramowitz & Stegun 4.4.46, √(1 − |x|)·P₇(|x|) (error ≤ 2.2e-8), mirrored
 *   below 0;
 * - cos θ on [0, π/3] (the cubic's third of an acos): Taylor to θ¹⁰, error ≤ 3.6e-9;
 * - sin and cos of |x| ≤ 64: the nearest multiple k of π/2 taken off in two parts (Cody & Waite),
 *   Taylor to r⁹ and r¹⁰ on |r| ≤ π/4 (error ≤ 2e-9), the quadrant from k;
 * - atan2: atan of min/max on [0, 1], reduced past tan(π/8) by atan a = π/4 + atan((a − 1)/(a + 1)),
 *   its series to z¹⁵ (error ≤ 1e-8), then the octant; atan2(0, 0) = 0;
 * - the cube root of x ≥ 0: e^{ln x / 3} (0 below 1e-30). */
inline float16 mb_acos(float16 x) {
  float16 ax = fmin(fabs(x), 1.0f);
  float16 p = -0.0012624911f;
  p = p * ax + 0.0066700901f;
  p = p * ax - 0.0170881256f;
  p = p * ax + 0.0308918810f;
  p = p * ax - 0.0501743046f;
  p = p * ax + 0.0889789874f;
  p = p * ax - 0.2145988016f;
  p = p * ax + 1.5707963050f;
  float16 r = sqrt(1.0f - ax) * p;
  return select(r, 3.14159265f - r, isless(x, 0.0f));
}
inline float16 mb_cos_small(float16 t) {
  float16 t2 = t * t;
  return 1.0f - t2 * 0.5f * (1.0f - t2 * (1.0f / 12) * (1.0f - t2 * (1.0f / 30) * (1.0f - t2 * (1.0f / 56) *
         (1.0f - t2 * (1.0f / 90)))));
}
inline void mb_sincos(float16 x, float16* s, float16* c) {
  float16 k = ST_RINT(x * 0.636619772f);
  float16 r = (x - k * 1.57079637f) + k * 4.37113883e-8f;
  float16 r2 = r * r;
  float16 sr = r * (1.0f - r2 * (1.0f / 6) * (1.0f - r2 * (1.0f / 20) * (1.0f - r2 * (1.0f / 42) * (1.0f - r2 * (1.0f / 72)))));
  float16 cr = mb_cos_small(r);
  int16 q = convert_int16(k) & 3;
  int16 swap = (q & 1) != 0;
  float16 ss = select(sr, cr, swap), cc = select(cr, sr, swap);
  *s = select(ss, -ss, q >= 2);
  *c = select(cc, -cc, (q == 1) | (q == 2));
}
inline float16 mb_atan2(float16 y, float16 x) {
  float16 ax = fabs(x), ay = fabs(y);
  float16 hi = fmax(ax, ay), lo = fmin(ax, ay);
  float16 a = select(lo / hi, (float16)0.0f, isequal(hi, 0.0f));
  int16 far = isgreater(a, 0.414213562f);
  float16 z = select(a, (a - 1.0f) / (a + 1.0f), far), z2 = z * z;
  float16 r = z * (1.0f - z2 * (1.0f / 3 - z2 * (1.0f / 5 - z2 * (1.0f / 7 - z2 * (1.0f / 9 - z2 * (1.0f / 11 -
              z2 * (1.0f / 13 - z2 * (1.0f / 15))))))));
  r = select(r, r + 0.785398163f, far);
  r = select(r, 1.57079633f - r, isgreater(ay, ax));
  r = select(r, 3.14159265f - r, isless(x, 0.0f));
  return select(r, -r, isless(y, 0.0f));
}
inline float16 mb_cbrt(float16 x) {
  return select(mb_exp_signed(mb_log(fmax(x, 1e-30f)) * (1.0f / 3)), (float16)0.0f, isless(x, 1e-30f));
}

/* A fragment's absorbance −ln(1 − α). Every moment and the resolve's e^{−b0} come from this one
 * value; α is held below 1 so that an opaque fragment's absorbance stays finite (≈ 13.8: what it
 * lets through, 1e-6, is below any 8-bit or half-float output's step). */
inline float16 mboit_absorbance(float16 alpha) { return -mb_log(1.0f - fmin(fmax(alpha, 0.0f), 1.0f - 1e-6f)); }

#if ST_TINT
/* A material's filter as absorbance per channel, −ln filter, the filter held at 1e-6 and above as
 * α is held below 1 (a black filter's channel passes 1e-6: below any output's step). */
inline float3 mboit_filter_absorbance(float3 filter) { return -log(fmax(filter, (float3)(1e-6f))); }
#endif

/* View-space distance from window depth (OpenGL projection), as wboit.cl computes it. */
inline float16 mb_view_depth(float16 zwin, float near, float far) {
  float16 zndc = 2.0f * zwin - 1.0f;
  return (2.0f * near * far) / ((far + near) - zndc * (far - near));
}

/* The paper's depth warp: log view depth, mapped from [near, far] to [−1, 1]; `w` is
 * (ln near, 2 / (ln far − ln near)), computed once a tile. */
inline float16 mb_warp(float16 zwin, float near, float far, float2 w) {
  float16 d = clamp(mb_view_depth(zwin, near, far), near, far);
  return clamp((mb_log(d) - w.x) * w.y - 1.0f, -1.0f, 1.0f);
}

/* ---- power moments: B[i][j] = m[i + j] (m[0] = 1), n = 2 or 4 (4 or 8 moments) ---- */

/* LDLᵀ of the (n+1)×(n+1) Hankel matrix; L strictly lower, unit diagonal. */
inline void mb_hankel_ldl(const float16* m, int n, float16 L[5][5], float16* D) {
  for (int i = 0; i <= n; ++i) {
    for (int j = 0; j < i; ++j) {
      float16 s = m[i + j];
      for (int k = 0; k < j; ++k) s -= L[i][k] * L[j][k] * D[k];
      L[i][j] = s / D[j];
    }
    float16 s = m[2 * i];
    for (int k = 0; k < i; ++k) s -= L[i][k] * L[i][k] * D[k];
    D[i] = fmax(s, MB_D_MIN);
  }
}

/* y = L⁻¹ v(x) for v(x) = (1, x, .., x^n), and returns K(x, x) = Σ y_k² / D_k (≥ 1: y_0 = 1 = D_0). */
inline float16 mb_power_kernel(float16 L[5][5], const float16* D, int n, float16 x, float16* y) {
  float16 p = (float16)1.0f, K = (float16)0.0f;
  for (int i = 0; i <= n; ++i) {
    float16 s = p;
    for (int k = 0; k < i; ++k) s -= L[i][k] * y[k];
    y[i] = s;
    K += s * s / D[i];
    p *= x;
  }
  return K;
}

/* The roots of q2·x² + q1·x + q0 (real when B is positive definite), by the stable formula. */
inline void mb_quadratic_roots(float16 q0, float16 q1, float16 q2, float16* r) {
  float16 s = sqrt(fmax(q1 * q1 - 4.0f * q2 * q0, 0.0f));
  float16 t = -0.5f * (q1 + copysign(s, q1));
  r[0] = t / q2;
  r[1] = q0 / t;
}

/* The largest root of the real-rooted monic cubic m³ + a·m² + b·m + c (Viète's trigonometric form). */
inline float16 mb_cubic_largest(float16 a, float16 b, float16 c) {
  float16 P = fmin(b - a * a * (1.0f / 3), -1e-12f);
  float16 Q = a * (2.0f / 27) * a * a - a * b * (1.0f / 3) + c;
  float16 k = sqrt(-P * (1.0f / 3));
  float16 arg = clamp(-Q / (2.0f * k * k * k), -1.0f, 1.0f);
  return 2.0f * k * mb_cos_small(mb_acos(arg) * (1.0f / 3)) - a * (1.0f / 3);
}

/* The roots of the real-rooted quartic Σ q_k x^k (Ferrari: the depressed quartic split into two
 * quadratics by the resolvent cubic's largest root). */
inline void mb_quartic_roots(const float16* q, float16* r) {
  float16 big = fmax(fmax(fabs(q[0]), fabs(q[1])), fmax(fmax(fabs(q[2]), fabs(q[3])), fabs(q[4])));
  /* a vanishing leading coefficient is a root near infinity: put it far away, finitely */
  float16 q4 = copysign(fmax(fabs(q[4]), 1e-6f * big + 1e-30f), q[4]);
  float16 a = q[3] / q4, b = q[2] / q4, c = q[1] / q4, d = q[0] / q4;
  float16 a2 = a * a;
  float16 p = b - 0.375f * a2;
  float16 qq = c - 0.5f * a * b + 0.125f * a2 * a;
  float16 rr = d - 0.25f * a * c + 0.0625f * a2 * b - (3.0f / 256) * a2 * a2;
  float16 m = fmax(mb_cubic_largest(p, 0.25f * p * p - rr, -0.125f * qq * qq), 1e-12f);
  float16 s = sqrt(2.0f * m);
  float16 h = 0.5f * p + m, g = qq / (2.0f * s);
  float16 e1 = sqrt(fmax(s * s - 4.0f * (h + g), 0.0f)); /* y² − s·y + (h + g) */
  float16 e2 = sqrt(fmax(s * s - 4.0f * (h - g), 0.0f)); /* y² + s·y + (h − g) */
  float16 shift = -0.25f * a;
  r[0] = 0.5f * (s + e1) + shift;
  r[1] = 0.5f * (s - e1) + shift;
  r[2] = 0.5f * (-s + e2) + shift;
  r[3] = 0.5f * (-s - e2) + shift;
}

/* F(z) from the LDLᵀ factors of the 2n normalized, biased power moments' Hankel matrix. */
inline float16 mb_power_front(float16 L[5][5], const float16* D, int n, float16 z, float eta) {
  float16 y[5], q[5], r[4];
  float16 Kz = mb_power_kernel(L, D, n, z, y);
  /* q = B⁻¹ v(z): the kernel polynomial's coefficients */
  for (int i = n; i >= 0; --i) {
    float16 s = y[i] / D[i];
    for (int k = i + 1; k <= n; ++k) s -= L[k][i] * q[k];
    q[i] = s;
  }
  if (n == 2) mb_quadratic_roots(q[0], q[1], q[2], r);
  else mb_quartic_roots(q, r);
  float16 F = eta / Kz;
  for (int i = 0; i < n; ++i) {
    float16 x = clamp(r[i], -MB_ROOT_BOUND, MB_ROOT_BOUND); /* NaN, ±inf: to a bound */
    float16 w = 1.0f / mb_power_kernel(L, D, n, x, y);
    F += select((float16)0.0f, w, isless(x, z));
  }
  return F;
}

/* ---- trigonometric moments: B[j][k] = m_{k−j} (m_0 = 1, m_{−k} = conj m_k), 3 of them ---- */

typedef struct {
  float16 re, im;
} Cx16;

inline Cx16 cmplx(float16 re, float16 im) {
  Cx16 c = {re, im};
  return c;
}
inline Cx16 cmplx_add(Cx16 a, Cx16 b) { return cmplx(a.re + b.re, a.im + b.im); }
inline Cx16 cmplx_sub(Cx16 a, Cx16 b) { return cmplx(a.re - b.re, a.im - b.im); }
inline Cx16 cmplx_mul(Cx16 a, Cx16 b) { return cmplx(a.re * b.re - a.im * b.im, a.re * b.im + a.im * b.re); }
inline Cx16 cmplx_conj(Cx16 a) { return cmplx(a.re, -a.im); }
inline Cx16 cmplx_scale(Cx16 a, float16 s) { return cmplx(a.re * s, a.im * s); }
inline float16 cmplx_norm2(Cx16 a) { return a.re * a.re + a.im * a.im; }
inline Cx16 cmplx_div(Cx16 a, Cx16 b) {
  float16 n = fmax(cmplx_norm2(b), 1e-30f);
  return cmplx_scale(cmplx_mul(a, cmplx_conj(b)), 1.0f / n);
}
/* The principal square root and a cube root, in polar form. */
inline Cx16 cmplx_sqrt(Cx16 a) {
  float16 r = sqrt(sqrt(cmplx_norm2(a))), t = 0.5f * mb_atan2(a.im, a.re), s, c;
  mb_sincos(t, &s, &c);
  return cmplx(r * c, r * s);
}
inline Cx16 cmplx_cbrt(Cx16 a) {
  float16 r = mb_cbrt(sqrt(cmplx_norm2(a))), t = mb_atan2(a.im, a.re) * (1.0f / 3), s, c;
  mb_sincos(t, &s, &c);
  return cmplx(r * c, r * s);
}

/* The Toeplitz matrix's entry (i, j) = m_{i−j} from m[1..3] (B = Σ a·v vᴴ, v_k = e^{ikφ}; m0 = 1). */
inline Cx16 mb_toeplitz(const Cx16* m, int i, int j) {
  if (i == j) return cmplx((float16)1.0f, (float16)0.0f);
  return i > j ? m[i - j - 1] : cmplx_conj(m[j - i - 1]);
}

/* LDLᴴ of the 4×4 Hermitian Toeplitz matrix. */
inline void mb_toeplitz_ldl(const Cx16* m, Cx16 L[4][4], float16* D) {
  for (int i = 0; i < 4; ++i) {
    for (int j = 0; j < i; ++j) {
      Cx16 s = mb_toeplitz(m, i, j);
      for (int k = 0; k < j; ++k) s = cmplx_sub(s, cmplx_scale(cmplx_mul(L[i][k], cmplx_conj(L[j][k])), D[k]));
      L[i][j] = cmplx_scale(s, 1.0f / D[j]);
    }
    float16 s = (float16)1.0f;
    for (int k = 0; k < i; ++k) s -= cmplx_norm2(L[i][k]) * D[k];
    D[i] = fmax(s, MB_D_MIN);
  }
}

/* y = L⁻¹ v(θ), v_k = e^{ikθ}; returns K(θ, θ) = Σ |y_k|² / D_k (≥ 1). */
inline float16 mb_trig_kernel(Cx16 L[4][4], const float16* D, float16 theta, Cx16* y) {
  float16 st, ct;
  mb_sincos(theta, &st, &ct);
  Cx16 e = cmplx(ct, st), p = cmplx((float16)1.0f, (float16)0.0f);
  float16 K = (float16)0.0f;
  for (int i = 0; i < 4; ++i) {
    Cx16 s = p;
    for (int k = 0; k < i; ++k) s = cmplx_sub(s, cmplx_mul(L[i][k], y[k]));
    y[i] = s;
    K += cmplx_norm2(s) / D[i];
    p = cmplx_mul(p, e);
  }
  return K;
}

/* The roots of the cubic Σ q_k w^k (complex coefficients; Cardano, on the branch of the larger
 * cube so that no difference cancels). */
inline void mb_cubic_roots_cx(const Cx16* q, Cx16* w) {
  float16 big = fmax(fmax(cmplx_norm2(q[0]), cmplx_norm2(q[1])), fmax(cmplx_norm2(q[2]), cmplx_norm2(q[3])));
  /* a vanishing leading coefficient is a root near infinity: keep it finite */
  int16 small = isless(cmplx_norm2(q[3]), 1e-12f * big + 1e-30f);
  Cx16 q3 = cmplx(select(q[3].re, sqrt(1e-12f * big + 1e-30f), small), select(q[3].im, (float16)0.0f, small));
  Cx16 A = cmplx_div(q[2], q3), B = cmplx_div(q[1], q3), C = cmplx_div(q[0], q3);
  Cx16 A2 = cmplx_mul(A, A);
  Cx16 P = cmplx_sub(B, cmplx_scale(A2, (float16)(1.0f / 3)));
  Cx16 Q = cmplx_add(cmplx_sub(cmplx_scale(cmplx_mul(A2, A), (float16)(2.0f / 27)), cmplx_scale(cmplx_mul(A, B), (float16)(1.0f / 3))), C);
  Cx16 halfQ = cmplx_scale(Q, (float16)-0.5f);
  Cx16 s = cmplx_sqrt(cmplx_add(cmplx_mul(halfQ, halfQ), cmplx_scale(cmplx_mul(cmplx_mul(P, P), P), (float16)(1.0f / 27))));
  Cx16 ua = cmplx_add(halfQ, s), ub = cmplx_sub(halfQ, s);
  int16 pick_a = isgreaterequal(cmplx_norm2(ua), cmplx_norm2(ub));
  Cx16 u = cmplx_cbrt(cmplx(select(ub.re, ua.re, pick_a), select(ub.im, ua.im, pick_a)));
  int16 none = isless(cmplx_norm2(u), (float16)1e-30f); /* a triple root: P = Q = 0 */
  Cx16 shift = cmplx_scale(A, (float16)(-1.0f / 3));
  Cx16 omega = cmplx((float16)-0.5f, (float16)0.866025404f);
  for (int k = 0; k < 3; ++k) {
    Cx16 t = cmplx_sub(u, cmplx_div(cmplx_scale(P, (float16)(1.0f / 3)), u));
    w[k] = cmplx_add(cmplx(select(t.re, (float16)0.0f, none), select(t.im, (float16)0.0f, none)), shift);
    u = cmplx_mul(u, omega);
  }
}

/* F(φ) from the LDLᴴ factors of the 3 normalized, biased trigonometric moments' Toeplitz matrix. */
inline float16 mb_trig_front(Cx16 L[4][4], const float16* D, float16 phi, float eta) {
  Cx16 y[4], q[4], w[3];
  float16 Kz = mb_trig_kernel(L, D, phi, y);
  for (int i = 3; i >= 0; --i) { /* q = B⁻¹ v(φ) */
    Cx16 s = cmplx_scale(y[i], 1.0f / D[i]);
    for (int k = i + 1; k < 4; ++k) s = cmplx_sub(s, cmplx_mul(cmplx_conj(L[k][i]), q[k]));
    q[i] = s;
  }
  /* the other points θ: K(θ, φ) = Σ q_k e^{−ikθ} = 0, roots in w = e^{−iθ} */
  mb_cubic_roots_cx(q, w);
  float16 F = eta / Kz;
  for (int i = 0; i < 3; ++i) {
    float16 t = -mb_atan2(w[i].im, w[i].re);
    t = select(t, t + 6.28318531f, isless(t, (float16)0.0f));
    float16 wt = 1.0f / mb_trig_kernel(L, D, t, y);
    F += select((float16)0.0f, wt, isless(t, phi));
  }
  return F;
}

/* The warped depth's angle: [−1, 1] to [0, 2π − wrap]. */
inline float16 mb_phase(float16 zw) { return (zw + 1.0f) * (3.14159265f - 0.5f * MB_WRAP); }

/* A pixel row's factored moments, computed once after the first walk (not per fragment): the
 * factorization's strictly lower entries L[i][j] (i > j, row by row; complex ones as re, im) and
 * then its pivots D — power moments 3 + 3 (4 moments) or 10 + 5 (8), trigonometric 12 + 4. */
#define MB_FAC 16
inline void mb_factor(const float16* mom, uint set, float16* fac) {
  if (set == ST_MBOIT_TRIG3) {
    Cx16 m[3] = {cmplx(mom[1], mom[2]), cmplx(mom[3], mom[4]), cmplx(mom[5], mom[6])};
    Cx16 L[4][4];
    float16 D[4];
    mb_toeplitz_ldl(m, L, D);
    int at = 0;
    for (int i = 1; i < 4; ++i)
      for (int j = 0; j < i; ++j) {
        fac[at++] = L[i][j].re;
        fac[at++] = L[i][j].im;
      }
    for (int i = 0; i < 4; ++i) fac[at++] = D[i];
  } else {
    const int n = set == ST_MBOIT_POWER8 ? 4 : 2;
    float16 m[MB_MAX], L[5][5], D[5];
    m[0] = (float16)1.0f;
    for (int k = 1; k < MB_MAX; ++k) m[k] = mom[k];
    mb_hankel_ldl(m, n, L, D);
    int at = 0;
    for (int i = 1; i <= n; ++i)
      for (int j = 0; j < i; ++j) fac[at++] = L[i][j];
    for (int i = 0; i <= n; ++i) fac[at++] = D[i];
  }
}

/* The share F of the absorbance in front of warped depth zw, in [0, 1], from the row's factors
 * (never NaN: fmax and fmin return the number of a NaN and a number). */
inline float16 mb_front(const float16* fac, uint set, float16 zw, float eta) {
  float16 F;
  int at = 0;
  if (set == ST_MBOIT_TRIG3) {
    Cx16 L[4][4];
    float16 D[4];
    for (int i = 1; i < 4; ++i)
      for (int j = 0; j < i; ++j) {
        L[i][j] = cmplx(fac[at], fac[at + 1]);
        at += 2;
      }
    for (int i = 0; i < 4; ++i) D[i] = fac[at++];
    F = mb_trig_front(L, D, mb_phase(zw), eta);
  } else {
    const int n = set == ST_MBOIT_POWER8 ? 4 : 2;
    float16 L[5][5], D[5];
    for (int i = 1; i <= n; ++i)
      for (int j = 0; j < i; ++j) L[i][j] = fac[at++];
    for (int i = 0; i <= n; ++i) D[i] = fac[at++];
    F = mb_power_front(L, D, n, zw, eta);
  }
  return fmin(fmax(F, 0.0f), 1.0f);
}

__kernel void raster_mboit(__global const StSetupTri* tris, __global const uint* bins, __global const uint* tile_start,
                           uint tiles_x, int width, int height, SHADE_INPUT_ARGS, float4 background, float near,
                           float far, uint set, float bias, float eta, __global float4* image,
                           __global uint* tile_stats) {
  uint tile = get_global_id(0);
  int tx0 = (int)(tile % tiles_x) * ST_TILE, ty0 = (int)(tile / tiles_x) * ST_TILE;
  const int moments = set == ST_MBOIT_POWER8 ? 9 : set == ST_MBOIT_TRIG3 ? 7 : 5; /* with b0 */
  float16 mom[ST_TILE][MB_MAX];
  int16 cnt[ST_TILE];
#if ST_TINT
  /* coloured transmission: each channel's total absorbance −ln Π (1 − α)·filter (b0 above then
   * sums their mean, which weighs the depth moments), and the alphas' alone (the coverage) */
  float16 b0c[ST_TILE][4];
#endif
  for (int j = 0; j < ST_TILE; ++j) {
    for (int k = 0; k < MB_MAX; ++k) mom[j][k] = (float16)0.0f;
    cnt[j] = (int16)0;
#if ST_TINT
    for (int q = 0; q < 4; ++q) b0c[j][q] = (float16)0.0f;
#endif
  }
  ShadeInputs in = SHADE_INPUTS_INIT;
  float16 px = convert_float16((int16)tx0 + LANES16) + 0.5f;
  const float2 warp = (float2)(log(near), 2.0f / (log(far) - log(near)));

  /* pass 1: the moments, from the fragments' alphas alone (no colour is shaded) */
  BinWalk bw = bin_walk(tris, bins, tile_start, tile, tx0, ty0);
  while (next_covering(&bw)) {
    __global const StSetupTri* t = bw.t;
    const StMaterial mt = in.materials[in.key_material[key_id_of(t)]];
#if ST_TINT
    const float3 lf = mboit_filter_absorbance(material_filter(t, &in));
    const float lf_mean = (lf.x + lf.y + lf.z) / 3.0f;
#endif
    for (int j = bw.c.j0; j <= bw.c.j1; ++j) {
      int16 m = cover_row(&bw.c);
      if (!any_lane(m)) continue;
      cnt[j] -= m;
      float16 a = select((float16)0.0f, mboit_absorbance(alpha_row(t, &mt, px, (float)(ty0 + j) + 0.5f, &in)), m);
#if ST_TINT
      b0c[j][0] += select((float16)0.0f, a + lf.x, m);
      b0c[j][1] += select((float16)0.0f, a + lf.y, m);
      b0c[j][2] += select((float16)0.0f, a + lf.z, m);
      b0c[j][3] += a;
      a = select((float16)0.0f, a + lf_mean, m);
#endif
      float16 zw = mb_warp(depth_row(t, bw.zcol, ty0 + j), near, far, warp);
      mom[j][0] += a;
      if (set == ST_MBOIT_TRIG3) {
        float16 phi = mb_phase(zw), sp, cp;
        mb_sincos(phi, &sp, &cp);
        Cx16 e = cmplx(cp, sp), p = e;
        for (int k = 0; k < 3; ++k) {
          mom[j][1 + 2 * k] += a * p.re;
          mom[j][2 + 2 * k] += a * p.im;
          p = cmplx_mul(p, e);
        }
      } else {
        float16 p = a;
        for (int k = 1; k < moments; ++k) {
          p *= zw;
          mom[j][k] += p;
        }
      }
    }
  }

  /* normalized and biased: (1 − β)·b / b0 + β·b* (b*: 4 power moments the paper's (0, 0.375, 0,
   * 0.375); 8 the uniform distribution's on [−1, 1]; trigonometric the uniform one's on the
   * circle, 0) */
  const float b4[4] = {0.0f, 0.375f, 0.0f, 0.375f};
  const float b8[8] = {0.0f, 1.0f / 3, 0.0f, 1.0f / 5, 0.0f, 1.0f / 7, 0.0f, 1.0f / 9};
  for (int j = 0; j < ST_TILE; ++j) {
    float16 inv = (1.0f - bias) / fmax(mom[j][0], 1e-30f);
    for (int k = 1; k < moments; ++k) {
      float target = set == ST_MBOIT_POWER8 ? b8[k - 1] : set == ST_MBOIT_POWER4 ? b4[k - 1] : 0.0f;
      mom[j][k] = mom[j][k] * inv + bias * target;
    }
  }
  /* factored once per row: the second walk's fragments share them */
  float16 fac[ST_TILE][MB_FAC];
  for (int j = 0; j < ST_TILE; ++j) mb_factor(mom[j], set, fac[j]);

  /* pass 2: each fragment weighted by the transmittance the moments give in front of it */
  float16 ar[ST_TILE], ag[ST_TILE], ab[ST_TILE], aa[ST_TILE];
  for (int j = 0; j < ST_TILE; ++j) ar[j] = ag[j] = ab[j] = aa[j] = (float16)0.0f;
#if ST_TINT
  float16 og[ST_TILE], ob[ST_TILE]; /* Σ T·opacity of the green and blue channels (aa: red's) */
  for (int j = 0; j < ST_TILE; ++j) og[j] = ob[j] = (float16)0.0f;
#endif
  bw = bin_walk(tris, bins, tile_start, tile, tx0, ty0);
  while (next_covering(&bw)) {
    __global const StSetupTri* t = bw.t;
    FlatColour fc = flat_colour(t, &in);
    PackedShade ps;
    int packed = packable(&fc) && pack_and_shade(t, &bw.c, tx0, ty0, &in, &ps);
#if ST_TINT
    const float3 filter = material_filter(t, &in);
#endif
    for (int j = bw.c.j0; j <= bw.c.j1; ++j) {
      int16 m = cover_row(&bw.c);
      if (!any_lane(m)) continue;
      Rgba16 c = packed ? unpack_row(&ps, j) : premultiplied_row(t, &fc, m, px, (float)(ty0 + j) + 0.5f, &in);
      float16 zw = mb_warp(depth_row(t, bw.zcol, ty0 + j), near, far, warp);
#if ST_TINT
      /* per channel: T_c = e^{−b0_c·F}, with the one F of the mean absorbance's moments; the
       * weights are the channel's opacity α + (1 − α)(1 − filter) (α itself for a white filter) */
      float16 F = mb_front(fac[j], set, zw, eta), o = 1.0f - c.a;
      float16 Tr = select((float16)0.0f, mb_exp(-b0c[j][0] * F), m);
      float16 Tg = select((float16)0.0f, mb_exp(-b0c[j][1] * F), m);
      float16 Tb = select((float16)0.0f, mb_exp(-b0c[j][2] * F), m);
      ar[j] += Tr * c.r;
      ag[j] += Tg * c.g;
      ab[j] += Tb * c.b;
      aa[j] += Tr * (c.a + o * (1.0f - filter.x));
      og[j] += Tg * (c.a + o * (1.0f - filter.y));
      ob[j] += Tb * (c.a + o * (1.0f - filter.z));
#else
      float16 T = mb_exp(-mom[j][0] * mb_front(fac[j], set, zw, eta));
      T = select((float16)0.0f, T, m);
      ar[j] += T * c.r;
      ag[j] += T * c.g;
      ab[j] += T * c.b;
      aa[j] += T * c.a;
#endif
    }
  }

  /* the resolve: the colours' transmittance-weighted mean, with the coverage 1 − e^{−b0} */
  for (int j = 0; j < ST_TILE && ty0 + j < height; ++j) {
#if ST_TINT
    /* each channel: its weighted mean colour times its own coverage 1 − e^{−b0_c}, over the
     * background through e^{−b0_c}; alpha is the alphas' coverage */
    float16 rr = mb_exp(-b0c[j][0]), rg = mb_exp(-b0c[j][1]), rb = mb_exp(-b0c[j][2]), ra = mb_exp(-b0c[j][3]);
    float16 kr = (1.0f - rr) / fmax(aa[j], 1e-30f), kg = (1.0f - rg) / fmax(og[j], 1e-30f),
            kb = (1.0f - rb) / fmax(ob[j], 1e-30f);
    size_t trow = (size_t)(ty0 + j) * width + tx0;
    for (int i = 0; i < ST_TILE && tx0 + i < width; ++i) {
      float4 reveal4 = (float4)(((float*)&rr)[i], ((float*)&rg)[i], ((float*)&rb)[i], ((float*)&ra)[i]);
      float4 c = (float4)(((float*)&ar[j])[i] * ((float*)&kr)[i], ((float*)&ag[j])[i] * ((float*)&kg)[i],
                          ((float*)&ab[j])[i] * ((float*)&kb)[i], 1.0f - reveal4.w);
      store_pixel(c + reveal4 * background, image + trow + i);
    }
#else
    float16 reveal = mb_exp(-mom[j][0]);
    float16 k = (1.0f - reveal) / fmax(aa[j], 1e-30f);
    size_t row = (size_t)(ty0 + j) * width + tx0;
    for (int i = 0; i < ST_TILE && tx0 + i < width; ++i) {
      float ki = ((float*)&k)[i], ri = ((float*)&reveal)[i];
      float4 c = (float4)(((float*)&ar[j])[i] * ki, ((float*)&ag[j])[i] * ki, ((float*)&ab[j])[i] * ki, 1.0f - ri);
      store_pixel(c + ri * background, image + row + i);
    }
#endif
  }
  stream_fence();
  write_coverage_stats(cnt, tile_stats + ST_TILE_STATS * tile);
}

