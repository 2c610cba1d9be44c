// strata — scalar reference rasterizer of docs/rasterization.md. See reference_raster.hpp.
//
// Build with -ffp-contract=off: every float expression below is meant to be evaluated exactly as
// written, one IEEE binary32 rounding per operation, no fused multiply-add. std::fma is not used.
#if defined(__clang__)
#pragma STDC FP_CONTRACT OFF
#endif

#include "reference_raster.hpp"

#include <algorithm>
#include <bit>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

#include <glm/gtc/matrix_transform.hpp>

namespace strata::ref {

static_assert(sizeof(float) == 4 && std::numeric_limits<float>::is_iec559, "binary32 floats required");

int64_t floor_div(int64_t a, int64_t b) {
  int64_t q = a / b;
  if ((a % b != 0) && (a < 0)) --q;  // b > 0
  return q;
}

bool fp_contract_is_off() {
  // (1 + 2⁻¹²)² = 1 + 2⁻¹¹ + 2⁻²⁴ rounds (ties to even) to 1 + 2⁻¹¹; fused, the 2⁻²⁴ survives.
  volatile float va = 1.0f + 0x1p-12f;
  volatile float vc = 1.0f + 0x1p-11f;
  const float a = va;
  const float c = vc;
  const float r = a * a - c;
  return r == 0.0f;
}

// ---- §1 ----------------------------------------------------------------------------------------

glm::mat4 view_projection(const strata::Camera& camera, int width, int height) {
  const glm::dvec3 eye(camera.eye.x, camera.eye.y, camera.eye.z);
  const glm::dvec3 target(camera.target.x, camera.target.y, camera.target.z);
  const glm::dvec3 up(camera.up.x, camera.up.y, camera.up.z);
  // Explicitly right-handed with clip z in [-w, w] (OpenGL), whatever GLM_FORCE_* says.
  const glm::dmat4 V = glm::lookAtRH(eye, target, up);
  const glm::dmat4 P = glm::perspectiveRH_NO(glm::radians(static_cast<double>(camera.fov_y_deg)),
                                             static_cast<double>(width) / static_cast<double>(height),
                                             static_cast<double>(camera.near),
                                             static_cast<double>(camera.far));
  const glm::dmat4 M = P * V;
  return glm::mat4(M);
}

glm::mat4 pixel_matrix(int width, int height) {
  glm::mat4 m(0.0f);
  m[0][0] = 2.0f / static_cast<float>(width);    // c.x = x·2/W − 1
  m[3][0] = -1.0f;
  m[1][1] = -2.0f / static_cast<float>(height);  // c.y = 1 − y·2/H
  m[3][1] = 1.0f;
  m[2][2] = 2.0f;                                // c.z = 2·z − 1  → window depth z
  m[3][2] = -1.0f;
  m[3][3] = 1.0f;                                // c.w = 1
  return m;
}

glm::vec4 transform(const glm::mat4& m, const strata::Vec3& p) {
  glm::vec4 c;
  for (int r = 0; r < 4; ++r) {
    const float a = m[0][r] * p.x;
    const float b = m[1][r] * p.y;
    const float s1 = a + b;
    const float cz = m[2][r] * p.z;
    const float s2 = s1 + cz;
    c[r] = s2 + m[3][r];
  }
  return c;
}

// ---- §2 ----------------------------------------------------------------------------------------

float guard_band_x(int width) { return (2.0f * kGuardBandPx) / static_cast<float>(width); }
float guard_band_y(int height) { return (2.0f * kGuardBandPx) / static_cast<float>(height); }

float plane_distance(int plane, const glm::vec4& c, float gx, float gy) {
  switch (plane) {
    case 0: return c.z + c.w;
    case 1: return c.w - c.z;
    case 2: { const float g = gx * c.w; return c.x + g; }
    case 3: { const float g = gx * c.w; return g - c.x; }
    case 4: { const float g = gy * c.w; return c.y + g; }
    case 5: { const float g = gy * c.w; return g - c.y; }
    default: throw std::logic_error("plane_distance: bad plane");
  }
}

static inline float lerp_contract(float a, float b, float t) {
  const float diff = b - a;
  const float step = t * diff;
  return a + step;
}

ClipOutcome clip_triangle(const ClipVertex (&tri)[3], float gx, float gy, std::vector<ClipVertex>& out,
                          ClipInterpolation mode) {
  out.clear();
  bool all_inside = true;
  for (int p = 0; p < 6; ++p) {
    int outside = 0;
    for (int k = 0; k < 3; ++k)
      if (!(plane_distance(p, tri[k].c, gx, gy) >= 0.0f)) ++outside;
    if (outside == 3) return ClipOutcome::Culled;
    if (outside != 0) all_inside = false;
  }
  out.assign(tri, tri + 3);
  if (all_inside) return ClipOutcome::Inside;

  std::vector<ClipVertex> next;
  for (int p = 0; p < 6 && out.size() >= 3; ++p) {
    next.clear();
    const size_t n = out.size();
    for (size_t k = 0; k < n; ++k) {
      const ClipVertex& a = out[k];
      const ClipVertex& b = out[(k + 1) % n];
      const float da = plane_distance(p, a.c, gx, gy);
      const float db = plane_distance(p, b.c, gx, gy);
      const bool ina = da >= 0.0f;
      const bool inb = db >= 0.0f;
      // §2: at most 9 vertices are held; more could only come from rounding
      if (ina && next.size() < 9) next.push_back(a);
      if (next.size() == 9) continue;
      if (ina != inb) {
        // FromInside: from the inside vertex towards the outside one. AlongWalk: from a towards b.
        const bool from_a = mode == ClipInterpolation::AlongWalk || ina;
        const ClipVertex& s0 = from_a ? a : b;
        const ClipVertex& s1 = from_a ? b : a;
        const float d0 = from_a ? da : db;
        const float d1 = from_a ? db : da;
        const float denom = d0 - d1;
        const float t = d0 / denom;
        ClipVertex r;
        for (int e = 0; e < 4; ++e) r.c[e] = lerp_contract(s0.c[e], s1.c[e], t);
        r.u = lerp_contract(s0.u, s1.u, t);
        r.v = lerp_contract(s0.v, s1.v, t);
        next.push_back(r);
      }
    }
    out.swap(next);
  }
  if (out.size() < 3) out.clear();
  return ClipOutcome::Clipped;
}

// ---- §3 ----------------------------------------------------------------------------------------

ScreenVertex project(const ClipVertex& cv, int width, int height) {
  const glm::vec4& c = cv.c;
  const float half_w = 0.5f * static_cast<float>(width);
  const float half_h = 0.5f * static_cast<float>(height);
  ScreenVertex s;
  const float ndc_x = c.x / c.w;
  const float ndc_y = c.y / c.w;
  const float ndc_z = c.z / c.w;
  const float sx = ndc_x + 1.0f;
  s.x_px = sx * half_w;
  const float sy = 1.0f - ndc_y;
  s.y_px = sy * half_h;
  const float hz = ndc_z * 0.5f;
  s.z = hz + 0.5f;
  const float fx = s.x_px * 256.0f;
  const float fy = s.y_px * 256.0f;
  // Callers check finiteness and range first; guard anyway so that the cast is defined.
  if (std::isfinite(fx) && std::isfinite(fy) && std::fabs(fx) < 2.0e9f && std::fabs(fy) < 2.0e9f) {
    s.X = static_cast<int32_t>(std::rint(fx));  // default rounding mode: ties to even
    s.Y = static_cast<int32_t>(std::rint(fy));
  }
  s.inv_w = 1.0f / c.w;
  s.u_w = cv.u / c.w;
  s.v_w = cv.v / c.w;
  s.u = cv.u;
  s.v = cv.v;
  return s;
}

// ---- §4, §5 ------------------------------------------------------------------------------------

namespace {

struct PlaneGeom {
  float x0, y0, x10, y10, x20, y20, D;
};

PlaneGeom plane_geometry(const ScreenVertex (&v)[3]) {
  PlaneGeom g{};
  const float x0 = static_cast<float>(v[0].X) / 256.0f;
  const float y0 = static_cast<float>(v[0].Y) / 256.0f;
  const float x1 = static_cast<float>(v[1].X) / 256.0f;
  const float y1 = static_cast<float>(v[1].Y) / 256.0f;
  const float x2 = static_cast<float>(v[2].X) / 256.0f;
  const float y2 = static_cast<float>(v[2].Y) / 256.0f;
  g.x0 = x0;
  g.y0 = y0;
  g.x10 = x1 - x0;
  g.y10 = y1 - y0;
  g.x20 = x2 - x0;
  g.y20 = y2 - y0;
  // §5: D from the exact integer area (float products can cancel to 0 for slivers)
  const int64_t area2 = (int64_t(v[1].X) - v[0].X) * (int64_t(v[2].Y) - v[0].Y) -
                        (int64_t(v[2].X) - v[0].X) * (int64_t(v[1].Y) - v[0].Y);
  g.D = static_cast<float>(area2) * (1.0f / 65536.0f);
  return g;
}

Plane make_plane(const PlaneGeom& g, float f0, float f1, float f2) {
  Plane pl;
  pl.f0 = f0;
  const float d1 = f1 - f0;
  const float d2 = f2 - f0;
  const float ax = d1 * g.y20;
  const float bx = d2 * g.y10;
  const float nx = ax - bx;
  pl.fx = nx / g.D;
  const float ay = d2 * g.x10;
  const float by = d1 * g.x20;
  const float ny = ay - by;
  pl.fy = ny / g.D;
  return pl;
}

float eval_plane(const Plane& pl, float x0, float y0, int i, int j) {
  const float cx = static_cast<float>(i) + 0.5f;
  const float cy = static_cast<float>(j) + 0.5f;
  const float ddx = cx - x0;
  const float ddy = cy - y0;
  const float tx = pl.fx * ddx;
  const float s = pl.f0 + tx;
  const float ty = pl.fy * ddy;
  return s + ty;
}

bool screen_vertex_finite(const ScreenVertex& s) {
  return std::isfinite(s.x_px) && std::isfinite(s.y_px) && std::isfinite(s.z) && std::isfinite(s.inv_w) &&
         std::isfinite(s.u_w) && std::isfinite(s.v_w) && std::fabs(s.x_px) < 4.0e6f &&
         std::fabs(s.y_px) < 4.0e6f;
}

enum class SetupResult { Accepted, Degenerate, Empty, NonFinite };

SetupResult setup_one(const ScreenVertex (&in)[3], uint32_t prim, int width, int height, RefTriangle& t) {
  for (const ScreenVertex& s : in)
    if (!screen_vertex_finite(s)) return SetupResult::NonFinite;
  t = RefTriangle{};
  t.prim = prim;
  t.vtx[0] = in[0];
  t.vtx[1] = in[1];
  t.vtx[2] = in[2];
  const int64_t X0 = in[0].X, Y0 = in[0].Y, X1 = in[1].X, Y1 = in[1].Y, X2 = in[2].X, Y2 = in[2].Y;
  int64_t area2 = (X1 - X0) * (Y2 - Y0) - (X2 - X0) * (Y1 - Y0);
  if (area2 == 0) return SetupResult::Degenerate;
  if (area2 > 0) {
    std::swap(t.vtx[1], t.vtx[2]);
    t.back_facing = true;
    area2 = -area2;
  }
  t.area2 = area2;

  int64_t minX = t.vtx[0].X, maxX = minX, minY = t.vtx[0].Y, maxY = minY;
  for (int e = 0; e < 3; ++e) {
    const ScreenVertex& a = t.vtx[e];
    const ScreenVertex& b = t.vtx[(e + 1) % 3];
    const int64_t Xi = a.X, Yi = a.Y;
    const int64_t dx = static_cast<int64_t>(b.X) - Xi;
    const int64_t dy = static_cast<int64_t>(b.Y) - Yi;
    const bool top_left = (dy > 0) || (dy == 0 && dx < 0);
    const int64_t bias = top_left ? 0 : 1;
    const int64_t c = dy * (128 - Xi) - dx * (128 - Yi);
    t.A[e] = dy;
    t.B[e] = -dx;
    t.K[e] = floor_div(c - bias, 256);
    t.bias[e] = static_cast<int32_t>(bias);
    minX = std::min<int64_t>(minX, a.X);
    maxX = std::max<int64_t>(maxX, a.X);
    minY = std::min<int64_t>(minY, a.Y);
    maxY = std::max<int64_t>(maxY, a.Y);
  }
  // The pixels whose centres 256·i + 128 lie in [minX, maxX] (and likewise j), clamped to the image:
  // i from ceil((minX − 128) / 256) to floor((maxX − 128) / 256). Covered centres lie in the closed
  // triangle, hence in this box, so the box never cuts coverage; an empty box drops the triangle.
  const int64_t i0 = std::max<int64_t>(0, -floor_div(128 - minX, 256));
  const int64_t j0 = std::max<int64_t>(0, -floor_div(128 - minY, 256));
  const int64_t i1 = std::min<int64_t>(width - 1, floor_div(maxX - 128, 256));
  const int64_t j1 = std::min<int64_t>(height - 1, floor_div(maxY - 128, 256));
  if (i0 > i1 || j0 > j1) return SetupResult::Empty;
  t.bbox[0] = static_cast<int>(i0);
  t.bbox[1] = static_cast<int>(j0);
  t.bbox[2] = static_cast<int>(i1);
  t.bbox[3] = static_cast<int>(j1);

  const PlaneGeom g = plane_geometry(t.vtx);
  t.x0 = g.x0;
  t.y0 = g.y0;
  t.z = make_plane(g, t.vtx[0].z, t.vtx[1].z, t.vtx[2].z);
  t.inv_w = make_plane(g, t.vtx[0].inv_w, t.vtx[1].inv_w, t.vtx[2].inv_w);
  t.u_w = make_plane(g, t.vtx[0].u_w, t.vtx[1].u_w, t.vtx[2].u_w);
  t.v_w = make_plane(g, t.vtx[0].v_w, t.vtx[1].v_w, t.vtx[2].v_w);
  return SetupResult::Accepted;
}

void check_size(int width, int height) {
  if (width < 1 || height < 1 || width > kMaxImageSide || height > kMaxImageSide)
    throw std::invalid_argument("reference rasterizer: image size " + std::to_string(width) + "x" +
                                std::to_string(height) + " outside 1..8192");
}

}  // namespace

std::vector<RefTriangle> setup(const std::vector<strata::Vec3>& positions, const glm::mat4& m, int width,
                               int height, RefStats* stats, const RefOptions& options) {
  check_size(width, height);
  if (positions.size() % 3 != 0)
    throw std::invalid_argument("reference rasterizer: positions.size() is not a multiple of 3");
  RefStats st;
  const size_t n = positions.size() / 3;
  st.triangles = static_cast<uint32_t>(n);
  const float gx = guard_band_x(width);
  const float gy = guard_band_y(height);
  std::vector<RefTriangle> result;
  std::vector<ClipVertex> poly;
  for (size_t tri = 0; tri < n; ++tri) {
    const uint32_t prim = static_cast<uint32_t>(tri);
    ClipVertex src[3];
    bool finite = true;
    for (int k = 0; k < 3; ++k) {
      src[k].c = transform(m, positions[3 * tri + static_cast<size_t>(k)]);
      for (int e = 0; e < 4; ++e) finite = finite && std::isfinite(src[k].c[e]);
    }
    if (!finite) {
      ++st.nan;
      continue;
    }
    src[0].u = 0.0f; src[0].v = 0.0f;
    src[1].u = 1.0f; src[1].v = 0.0f;
    src[2].u = 0.0f; src[2].v = 1.0f;
    const ClipOutcome oc = clip_triangle(src, gx, gy, poly, options.clip);
    if (oc == ClipOutcome::Culled) {
      ++st.culled;
      continue;
    }
    if (poly.size() < 3) {  // clipping removed it entirely (§7: culled)
      ++st.culled;
      continue;
    }
    if (oc == ClipOutcome::Clipped) ++st.clipped;
    std::vector<ScreenVertex> sv(poly.size());
    for (size_t k = 0; k < poly.size(); ++k) sv[k] = project(poly[k], width, height);
    bool nonfinite_counted = false;
    for (size_t k = 1; k + 1 < sv.size(); ++k) {
      const ScreenVertex fan[3] = {sv[0], sv[k], sv[k + 1]};
      RefTriangle t;
      switch (setup_one(fan, prim, width, height, t)) {
        case SetupResult::Accepted:
          ++st.setup_triangles;
          result.push_back(t);
          break;
        case SetupResult::Degenerate:
          ++st.degenerate;
          break;
        case SetupResult::Empty:  // no pixel centre in its (clamped) box: dropped, not counted
          break;
        case SetupResult::NonFinite:
          if (!nonfinite_counted) ++st.nan;  // unreachable for sane matrices; see the report
          nonfinite_counted = true;
          break;
      }
    }
  }
  if (stats) *stats = st;
  return result;
}

bool covers(const RefTriangle& t, int i, int j) {
  for (int e = 0; e < 3; ++e) {
    const int64_t val = t.A[e] * static_cast<int64_t>(i) + t.B[e] * static_cast<int64_t>(j) + t.K[e];
    if (val < 0) return false;
  }
  return true;
}

bool covers_direct(const RefTriangle& t, int i, int j) {
  const int64_t PX = 256 * static_cast<int64_t>(i) + 128;
  const int64_t PY = 256 * static_cast<int64_t>(j) + 128;
  for (int e = 0; e < 3; ++e) {
    const ScreenVertex& a = t.vtx[e];
    const ScreenVertex& b = t.vtx[(e + 1) % 3];
    const int64_t dx = static_cast<int64_t>(b.X) - a.X;
    const int64_t dy = static_cast<int64_t>(b.Y) - a.Y;
    const int64_t E = dy * (PX - a.X) - dx * (PY - a.Y);
    const bool top_left = (dy > 0) || (dy == 0 && dx < 0);
    if (E - (top_left ? 0 : 1) < 0) return false;
  }
  return true;
}

RefFragment fragment(const RefTriangle& t, int i, int j) {
  RefFragment f;
  f.x = i;
  f.y = j;
  f.prim = t.prim;
  f.back_facing = t.back_facing;
  float z = eval_plane(t.z, t.x0, t.y0, i, j);
  if (std::isnan(z)) z = 0.0f;
  else if (z < 0.0f) z = 0.0f;
  else if (z > 1.0f) z = 1.0f;
  f.z = z;
  const float iw = eval_plane(t.inv_w, t.x0, t.y0, i, j);
  const float uw = eval_plane(t.u_w, t.x0, t.y0, i, j);
  const float vw = eval_plane(t.v_w, t.x0, t.y0, i, j);
  f.u = uw / iw;
  f.v = vw / iw;
  return f;
}

std::vector<RefFragment> rasterize(const std::vector<strata::Vec3>& positions, const glm::mat4& m, int width,
                                   int height, RefStats* stats, const RefOptions& options) {
  const std::vector<RefTriangle> tris = setup(positions, m, width, height, stats, options);
  std::vector<RefFragment> out;
  for (const RefTriangle& t : tris)
    for (int j = t.bbox[1]; j <= t.bbox[3]; ++j)
      for (int i = t.bbox[0]; i <= t.bbox[2]; ++i)
        if (covers(t, i, j)) out.push_back(fragment(t, i, j));
  return out;
}

uint64_t fragment_key(const RefFragment& f, const std::vector<uint32_t>* key_ids) {
  const uint32_t id = key_ids ? key_ids->at(f.prim) : f.prim;
  return (static_cast<uint64_t>(std::bit_cast<uint32_t>(f.z)) << 32) | static_cast<uint64_t>(id);
}

std::vector<uint64_t> nearest_keys(const std::vector<RefFragment>& fragments, int width, int height,
                                   const std::vector<uint32_t>* key_ids) {
  check_size(width, height);
  std::vector<uint64_t> keys(static_cast<size_t>(width) * static_cast<size_t>(height), ~0ull);
  for (const RefFragment& f : fragments) {
    if (f.x < 0 || f.y < 0 || f.x >= width || f.y >= height) continue;
    uint64_t& k = keys[static_cast<size_t>(f.y) * static_cast<size_t>(width) + static_cast<size_t>(f.x)];
    k = std::min(k, fragment_key(f, key_ids));
  }
  return keys;
}

std::vector<uint32_t> pixel_counts(const std::vector<RefFragment>& fragments, int width, int height) {
  check_size(width, height);
  std::vector<uint32_t> counts(static_cast<size_t>(width) * static_cast<size_t>(height), 0u);
  for (const RefFragment& f : fragments) {
    if (f.x < 0 || f.y < 0 || f.x >= width || f.y >= height) continue;
    ++counts[static_cast<size_t>(f.y) * static_cast<size_t>(width) + static_cast<size_t>(f.x)];
  }
  return counts;
}

}  // namespace strata::ref
