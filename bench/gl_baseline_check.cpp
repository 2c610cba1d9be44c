// strata-gl-check: smoke test and numbers for the OpenGL-on-CPU baseline (Mesa llvmpipe).
//
// First tiny correctness checks (orientation of nearest_ids, exact depth-peel compositing of three
// stacked screen quads, the GL 4.3 linked list and WBOIT on the same three), then a seeded scene at
// 1024x768: 64 large overlapping quads (2 triangles each) and 4000 small triangles, timed as a
// single layer (10 repeats) and as classic depth peeling with 8 layers and until done. Exit code 0
// on success, 1 on a failed check, 2 when llvmpipe/EGL is unavailable.
//
// usage: strata-gl-check [repeats=10]
#include "gl_baseline.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <string>
#include <vector>

namespace {

// Deterministic across standard libraries (unlike std::uniform_real_distribution).
struct Rng {
  uint64_t s;
  explicit Rng(uint64_t seed) : s(seed) {}
  uint64_t next() {
    uint64_t z = (s += 0x9E3779B97F4A7C15ull);
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
    return z ^ (z >> 31);
  }
  float uni(float a, float b) {
    return a + (b - a) * static_cast<float>(static_cast<double>(next() >> 11) * 0x1.0p-53);
  }
};

// Column-major perspective (OpenGL conventions, clip z in [-w, w]); camera at the origin looking
// down -z, so the view matrix is the identity and this is the view-projection.
void perspective(float fovy_deg, float aspect, float znear, float zfar, float m[16]) {
  const float f = 1.0f / std::tan(fovy_deg * 3.14159265f / 360.0f);
  std::fill(m, m + 16, 0.0f);
  m[0] = f / aspect;
  m[5] = f;
  m[10] = (zfar + znear) / (znear - zfar);
  m[11] = -1.0f;
  m[14] = 2.0f * zfar * znear / (znear - zfar);
}

void push(std::vector<float>& p, float x, float y, float z) {
  p.push_back(x);
  p.push_back(y);
  p.push_back(z);
}

struct Stats {
  double med, lo, hi;
};
Stats stats(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  const std::size_t n = v.size();
  const double med = n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
  return {med, v.front(), v.back()};
}

// Max over pixel centres of the number of triangles covering the centre (CPU, edge functions):
// what classic depth peeling must reach when no two fragments of a pixel share a depth.
int max_depth_complexity(const std::vector<float>& pos, const float m[16], int w, int h) {
  std::vector<int> count(static_cast<std::size_t>(w) * static_cast<std::size_t>(h), 0);
  for (std::size_t t = 0; t + 9 <= pos.size(); t += 9) {
    double sx[3], sy[3];
    bool behind = false;
    for (int v = 0; v < 3; ++v) {
      const float* p = pos.data() + t + static_cast<std::size_t>(v) * 3;
      const double cx = m[0] * p[0] + m[4] * p[1] + m[8] * p[2] + m[12];
      const double cy = m[1] * p[0] + m[5] * p[1] + m[9] * p[2] + m[13];
      const double cw = m[3] * p[0] + m[7] * p[1] + m[11] * p[2] + m[15];
      behind |= cw <= 0.0;
      sx[v] = (cx / cw + 1.0) * 0.5 * w;
      sy[v] = (cy / cw + 1.0) * 0.5 * h;
    }
    if (behind) continue; // the check scene has none
    const double area = (sx[1] - sx[0]) * (sy[2] - sy[0]) - (sx[2] - sx[0]) * (sy[1] - sy[0]);
    if (area == 0.0) continue;
    const int x0 = std::max(0, static_cast<int>(std::floor(std::min({sx[0], sx[1], sx[2]}))));
    const int x1 = std::min(w - 1, static_cast<int>(std::ceil(std::max({sx[0], sx[1], sx[2]}))));
    const int y0 = std::max(0, static_cast<int>(std::floor(std::min({sy[0], sy[1], sy[2]}))));
    const int y1 = std::min(h - 1, static_cast<int>(std::ceil(std::max({sy[0], sy[1], sy[2]}))));
    for (int y = y0; y <= y1; ++y)
      for (int x = x0; x <= x1; ++x) {
        const double px = x + 0.5, py = y + 0.5;
        bool in = true;
        for (int e = 0; e < 3 && in; ++e) {
          const int a = e, b = (e + 1) % 3;
          const double f = (sx[b] - sx[a]) * (py - sy[a]) - (sy[b] - sy[a]) * (px - sx[a]);
          in = area > 0 ? f >= 0 : f <= 0;
        }
        if (in) ++count[static_cast<std::size_t>(y) * static_cast<std::size_t>(w) + static_cast<std::size_t>(x)];
      }
  }
  return *std::max_element(count.begin(), count.end());
}

int failures = 0;
void expect(bool ok, const std::string& what) {
  std::printf("  [%s] %s\n", ok ? "ok" : "FAIL", what.c_str());
  if (!ok) ++failures;
}

void check_orientation(strata::gl::Baseline& gl) {
  const float ident[16] = {1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1};
  const int w = 64, h = 48;
  std::vector<float> p;
  // triangle 0: full screen at z = 0.5 (behind)
  push(p, -1, -1, 0.5f), push(p, 3, -1, 0.5f), push(p, -1, 3, 0.5f);
  // triangle 1: top-left quarter (NDC y > 0 is the top) at z = 0 (in front)
  push(p, -1, 1, 0), push(p, 0, 1, 0), push(p, -1, 0, 0);
  // triangle 2: bottom-right corner, behind triangle 0 -> never visible
  push(p, 1, -1, 0.9f), push(p, 0.5f, -1, 0.9f), push(p, 1, -0.5f, 0.9f);
  const std::vector<uint32_t> id = gl.nearest_ids(p, ident, w, h);
  auto at = [&](int x, int y) { return id[static_cast<std::size_t>(y) * w + static_cast<std::size_t>(x)]; };
  expect(at(2, 2) == 1, "nearest_ids: top-left pixel (row 0 = top) is triangle 1");
  expect(at(w - 3, h - 3) == 0, "nearest_ids: bottom-right pixel is triangle 0 (triangle 2 hidden)");
  expect(at(2, h - 3) == 0, "nearest_ids: bottom-left pixel is triangle 0");
  std::vector<float> q(p.begin() + 9, p.end()); // without the full-screen triangle
  const std::vector<uint32_t> id2 = gl.nearest_ids(q, ident, w, h);
  expect(id2[static_cast<std::size_t>(h - 3) * w + 2] == 0xFFFFFFFFu,
         "nearest_ids: uncovered pixel is 0xFFFFFFFF");
  expect(id2[2 * w + 2] == 0, "nearest_ids: ids are 0-based triangle indices");
}

void check_peel(strata::gl::Baseline& gl) {
  const float ident[16] = {1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1};
  const int w = 32, h = 32;
  std::vector<float> p, c;
  const float zs[3] = {0.5f, -0.5f, 0.0f}; // drawn in non-sorted order
  const float cols[3][4] = {{1, 0, 0, 0.5f}, {0, 1, 0, 0.25f}, {0, 0, 1, 0.75f}};
  for (int i = 0; i < 3; ++i) { // one full-screen triangle per layer
    push(p, -1, -1, zs[i]), push(p, 3, -1, zs[i]), push(p, -1, 3, zs[i]);
    c.insert(c.end(), cols[i], cols[i] + 4);
  }
  // expected: front to back by z (-0.5, 0, 0.5) = green, blue, red
  float C[3] = {0, 0, 0}, A = 0;
  for (int i : {1, 2, 0}) {
    const float a = cols[i][3];
    for (int k = 0; k < 3; ++k) C[k] += (1 - A) * a * cols[i][k];
    A += (1 - A) * a;
  }
  const strata::gl::PeelResult r = gl.depth_peel(p, c, ident, w, h, 0, 1);
  expect(r.layers == 3, "depth_peel: 3 stacked quads give 3 layers (got " + std::to_string(r.layers) + ")");
  const float* px = r.rgba.data() + (5 * w + 7) * 4;
  const bool close = std::fabs(px[0] - C[0]) < 1e-6f && std::fabs(px[1] - C[1]) < 1e-6f &&
                     std::fabs(px[2] - C[2]) < 1e-6f && std::fabs(px[3] - A) < 1e-6f;
  char buf[200];
  std::snprintf(buf, sizeof buf, "depth_peel: composite (%.4f %.4f %.4f %.4f), expected (%.4f %.4f %.4f %.4f)",
                static_cast<double>(px[0]), static_cast<double>(px[1]), static_cast<double>(px[2]),
                static_cast<double>(px[3]), static_cast<double>(C[0]), static_cast<double>(C[1]),
                static_cast<double>(C[2]), static_cast<double>(A));
  expect(close, buf);
  const strata::gl::PeelResult r2 = gl.depth_peel(p, c, ident, w, h, 2, 1);
  expect(r2.layers == 2, "depth_peel: max_layers = 2 stops after 2 layers");
}

// The GL 4.3 methods on the same three stacked full-screen triangles: the linked list composites
// exactly what depth peeling does; WBOIT gives 1 - prod(1 - a) as alpha and the weighted mean of
// the premultiplied colours (wboit.cl's weight) times that as colour.
void check_oit(strata::gl::Baseline& gl) {
  std::string why;
  if (!gl.has_gl43(&why)) {
    expect(false, "OpenGL 4.3 context: " + why);
    return;
  }
  const float ident[16] = {1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1};
  const int w = 32, h = 32;
  std::vector<float> p, c;
  const float zs[3] = {0.5f, -0.5f, 0.0f};
  const float cols[3][4] = {{1, 0, 0, 0.5f}, {0, 1, 0, 0.25f}, {0, 0, 1, 0.75f}};
  for (int i = 0; i < 3; ++i) {
    push(p, -1, -1, zs[i]), push(p, 3, -1, zs[i]), push(p, -1, 3, zs[i]);
    c.insert(c.end(), cols[i], cols[i] + 4);
  }
  float C[3] = {0, 0, 0}, A = 0;
  for (int i : {1, 2, 0}) {
    const float a = cols[i][3];
    for (int k = 0; k < 3; ++k) C[k] += (1 - A) * a * cols[i][k];
    A += (1 - A) * a;
  }
  const float bg[4] = {0, 0, 0, 0};
  const strata::gl::OitResult ll = gl.linked_list(p, c, ident, w, h, bg, 1);
  const float* px = ll.rgba.data() + (5 * w + 7) * 4;
  expect(std::fabs(px[0] - C[0]) < 1e-6f && std::fabs(px[1] - C[1]) < 1e-6f && std::fabs(px[2] - C[2]) < 1e-6f &&
             std::fabs(px[3] - A) < 1e-6f,
         "linked_list: composites the three layers as depth peeling does");
  expect(ll.fragments == 3u * w * h && ll.max_list == 3, "linked_list: counts 3 fragments in every pixel");
  const float n = 1.0f, f = 10.0f;
  double acc[4] = {0, 0, 0, 0}, reveal = 1;
  for (int i = 0; i < 3; ++i) {
    const double a = cols[i][3], d = 2.0 * n * f / ((f + n) - zs[i] * (f - n));
    const double d5 = d / 5, d200 = d / 200, d200_3 = d200 * d200 * d200;
    const double wt = a * std::clamp(10.0 / (1e-5 + d5 * d5 + d200_3 * d200_3), 1e-2, 3e3);
    for (int k = 0; k < 3; ++k) acc[k] += wt * a * cols[i][k];
    acc[3] += wt * a;
    reveal *= 1 - a;
  }
  const strata::gl::OitResult wb = gl.wboit(p, c, ident, w, h, n, f, bg, 1);
  const float* q = wb.rgba.data() + (5 * w + 7) * 4;
  bool ok = std::fabs(q[3] - (1 - reveal)) < 1e-5;
  for (int k = 0; k < 3; ++k) ok = ok && std::fabs(q[k] - acc[k] / acc[3] * (1 - reveal)) < 1e-4;
  expect(ok, "wboit: alpha 1 - prod(1 - a), colour the weighted mean (equation 7 weight)");
}

} // namespace

int main(int argc, char** argv) {
  const int repeats = argc > 1 ? std::max(1, std::atoi(argv[1])) : 10;
  std::string why;
  std::optional<strata::gl::Baseline> gl = strata::gl::Baseline::create(&why);
  if (!gl) {
    std::fprintf(stderr, "strata-gl-check: OpenGL baseline unavailable: %s\n", why.c_str());
    return 2;
  }
  try {
    const char* lp = std::getenv("LP_NUM_THREADS");
    std::printf("GL_RENDERER: %s\nGL_VERSION:  %s\nGL_VENDOR:   %s\nLP_NUM_THREADS: %s\n",
                gl->renderer().c_str(), gl->version().c_str(), gl->vendor().c_str(),
                lp ? lp : "(unset: llvmpipe default = number of CPUs)");

    std::printf("checks:\n");
    check_orientation(*gl);
    check_peel(*gl);
    check_oit(*gl);

    // --- the scene ---
    const int w = 1024, h = 768;
    Rng rng(20240601u);
    std::vector<float> pos, col;
    auto color = [&] {
      col.push_back(rng.uni(0.1f, 1.0f));
      col.push_back(rng.uni(0.1f, 1.0f));
      col.push_back(rng.uni(0.1f, 1.0f));
      col.push_back(rng.uni(0.2f, 0.7f));
    };
    for (int i = 0; i < 64; ++i) { // large quads, slightly tilted, overlapping
      const float cx = rng.uni(-1.5f, 1.5f), cy = rng.uni(-1.1f, 1.1f), z = rng.uni(-6.0f, -3.0f);
      const float hx = rng.uni(0.6f, 1.6f), hy = rng.uni(0.5f, 1.2f);
      const float dzx = rng.uni(-0.3f, 0.3f), dzy = rng.uni(-0.3f, 0.3f);
      const float x0 = cx - hx, x1 = cx + hx, y0 = cy - hy, y1 = cy + hy;
      auto zz = [&](float sx, float sy) { return z + sx * dzx + sy * dzy; };
      push(pos, x0, y0, zz(-1, -1)), push(pos, x1, y0, zz(1, -1)), push(pos, x1, y1, zz(1, 1));
      push(pos, x0, y0, zz(-1, -1)), push(pos, x1, y1, zz(1, 1)), push(pos, x0, y1, zz(-1, 1));
      color();
      col.insert(col.end(), col.end() - 4, col.end()); // same colour for both halves
    }
    for (int i = 0; i < 4000; ++i) { // small triangles
      const float cx = rng.uni(-2.5f, 2.5f), cy = rng.uni(-1.9f, 1.9f), z = rng.uni(-6.5f, -2.5f);
      for (int v = 0; v < 3; ++v)
        push(pos, cx + rng.uni(-0.06f, 0.06f), cy + rng.uni(-0.06f, 0.06f), z + rng.uni(-0.05f, 0.05f));
      color();
    }
    float mvp[16];
    perspective(60.0f, static_cast<float>(w) / static_cast<float>(h), 0.1f, 100.0f, mvp);
    const std::size_t ntri = pos.size() / 9;
    std::printf("scene: %zu triangles (64 quads = 128 large + 4000 small), %dx%d, seed 20240601\n",
                ntri, w, h);

    const std::vector<uint32_t> ids = gl->nearest_ids(pos, mvp, w, h);
    std::size_t covered = 0, big = 0;
    for (uint32_t v : ids) {
      covered += v != 0xFFFFFFFFu;
      big += v < 128u;
    }
    std::printf("nearest_ids: %zu of %zu pixels covered (%zu by a large quad)\n", covered, ids.size(), big);
    expect(covered > ids.size() / 2, "nearest_ids: the scene covers most of the image");

    std::vector<double> ms;
    gl->time_single_layer(pos, mvp, w, h, repeats, &ms);
    const Stats s1 = stats(ms);
    std::printf("single layer:        median %8.3f ms  (min %.3f, max %.3f, %d repeats)\n", s1.med,
                s1.lo, s1.hi, repeats);

    const strata::gl::PeelResult p8 = gl->depth_peel(pos, col, mvp, w, h, 8, repeats);
    const Stats s8 = stats(p8.ms);
    std::printf("depth_peel 8 layers: median %8.3f ms  (min %.3f, max %.3f, %d repeats), layers %d\n",
                s8.med, s8.lo, s8.hi, repeats, p8.layers);

    const strata::gl::PeelResult pa = gl->depth_peel(pos, col, mvp, w, h, 0, repeats);
    const Stats sa = stats(pa.ms);
    std::printf("depth_peel all:      median %8.3f ms  (min %.3f, max %.3f, %d repeats), layers %d"
                " (%.3f ms/layer)\n",
                sa.med, sa.lo, sa.hi, repeats, pa.layers, sa.med / std::max(1, pa.layers));
    const int complexity = max_depth_complexity(pos, mvp, w, h);
    std::printf("CPU reference: max depth complexity at pixel centres = %d\n", complexity);
    expect(std::abs(pa.layers - complexity) <= 1,
           "depth_peel: until-done layer count matches the CPU depth complexity (+-1 for edges)");
    double amax = 0, asum = 0;
    for (std::size_t i = 3; i < pa.rgba.size(); i += 4) {
      amax = std::max(amax, static_cast<double>(pa.rgba[i]));
      asum += static_cast<double>(pa.rgba[i]);
    }
    std::printf("depth_peel all: mean alpha %.4f, max alpha %.4f\n",
                asum / static_cast<double>(pa.rgba.size() / 4), amax);
    expect(amax <= 1.0 + 1e-6, "depth_peel: accumulated alpha <= 1");
    expect(pa.layers >= p8.layers, "depth_peel: until-done peels at least as many layers as 8");
  } catch (const std::exception& e) {
    std::fprintf(stderr, "strata-gl-check: %s\n", e.what());
    return 1;
  }
  std::printf("%d failed check(s)\n", failures);
  return failures ? 1 : 0;
}
