#include <cmath>
#include <functional>

#include "mesh_data.hpp"

namespace strata {
namespace {

constexpr float kPi = 3.14159265358979323846f;

MeshData single_material() {
  MeshData m;
  m.materials.push_back(Material{});
  return m;
}

void add_triangle(MeshData& m, const Vec3 p[3], const Vec3 nrm[3], const Vec2 uv[3]) {
  for (int k = 0; k < 3; ++k) {
    m.positions.push_back(p[k]);
    m.normals.push_back(nrm[k]);
    m.uvs.push_back(uv[k]);
  }
  m.triangle_material.push_back(0);
}

// Grid over parameters (i, j) in [0,nu]x[0,nv]; with U = d/di, V = d/dj the front side is U x V.
// Vertices come from `at`, evaluated per (i, j) only, so shared edges get bit-identical positions,
// and texture coordinates from `uv_at` (a seam's two sides get their own). Triangles whose two
// corners coincide (sphere poles) are skipped.
void grid(MeshData& m, int nu, int nv, const std::function<void(int, int, Vec3&, Vec3&)>& at,
          const std::function<Vec2(int, int)>& uv_at, bool skip_first_row_second, bool skip_last_row_first) {
  m.positions.reserve(m.positions.size() + std::size_t(nu) * nv * 6);
  for (int i = 0; i < nu; ++i)
    for (int j = 0; j < nv; ++j) {
      Vec3 p00, p10, p11, p01, n00, n10, n11, n01;
      at(i, j, p00, n00);
      at(i + 1, j, p10, n10);
      at(i + 1, j + 1, p11, n11);
      at(i, j + 1, p01, n01);
      const Vec2 q00 = uv_at(i, j), q10 = uv_at(i + 1, j), q11 = uv_at(i + 1, j + 1), q01 = uv_at(i, j + 1);
      if (!(skip_last_row_first && i == nu - 1)) {
        const Vec3 p[3] = {p00, p10, p11}, nn[3] = {n00, n10, n11};
        const Vec2 q[3] = {q00, q10, q11};
        add_triangle(m, p, nn, q);
      }
      if (!(skip_first_row_second && i == 0)) {
        const Vec3 p[3] = {p00, p11, p01}, nn[3] = {n00, n11, n01};
        const Vec2 q[3] = {q00, q11, q01};
        add_triangle(m, p, nn, q);
      }
    }
}

float lerp_coord(float half, int i, int n) { return i == n ? half : -half + 2.0f * half * float(i) / float(n); }

}  // namespace

MeshData make_plane(float width, float depth, int segments_x, int segments_z) {
  MeshData m = single_material();
  // U along +Z, V along +X: Z x X = +Y.
  grid(m, segments_z, segments_x,
       [&](int i, int j, Vec3& p, Vec3& n) {
         p = {lerp_coord(0.5f * width, j, segments_x), 0, lerp_coord(0.5f * depth, i, segments_z)};
         n = {0, 1, 0};
       },
       // s along +X, t along +Z: the image's top row at the far (−Z) edge seen from above
       [&](int i, int j) { return Vec2{float(j) / float(segments_x), float(i) / float(segments_z)}; }, false, false);
  return m;
}

MeshData make_quad(float width, float height, int segments_x, int segments_y) {
  MeshData m = single_material();
  grid(m, segments_x, segments_y,  // U along +X, V along +Y: X x Y = +Z
       [&](int i, int j, Vec3& p, Vec3& n) {
         p = {lerp_coord(0.5f * width, i, segments_x), lerp_coord(0.5f * height, j, segments_y), 0};
         n = {0, 0, 1};
       },
       // s along +X, t down from the top (+Y) edge: the image upright seen from the front
       [&](int i, int j) { return Vec2{float(i) / float(segments_x), 1.0f - float(j) / float(segments_y)}; }, false,
       false);
  return m;
}

MeshData make_box(Vec3 size) {
  MeshData m = single_material();
  const Vec3 h{0.5f * size.x, 0.5f * size.y, 0.5f * size.z};
  auto corner = [&](int x, int y, int z) { return Vec3{x ? h.x : -h.x, y ? h.y : -h.y, z ? h.z : -h.z}; };
  // Each face: outward normal and corners c0..c3 counter-clockwise seen from outside.
  struct Face {
    Vec3 n;
    int c[4][3];
  };
  static const Face faces[6] = {
      {{1, 0, 0}, {{1, 0, 1}, {1, 0, 0}, {1, 1, 0}, {1, 1, 1}}},
      {{-1, 0, 0}, {{0, 0, 0}, {0, 0, 1}, {0, 1, 1}, {0, 1, 0}}},
      {{0, 1, 0}, {{0, 1, 1}, {1, 1, 1}, {1, 1, 0}, {0, 1, 0}}},
      {{0, -1, 0}, {{0, 0, 0}, {1, 0, 0}, {1, 0, 1}, {0, 0, 1}}},
      {{0, 0, 1}, {{0, 0, 1}, {1, 0, 1}, {1, 1, 1}, {0, 1, 1}}},
      {{0, 0, -1}, {{1, 0, 0}, {0, 0, 0}, {0, 1, 0}, {1, 1, 0}}},
  };
  for (const Face& f : faces) {
    Vec3 c[4];
    for (int k = 0; k < 4; ++k) c[k] = corner(f.c[k][0], f.c[k][1], f.c[k][2]);
    const Vec3 nn[3] = {f.n, f.n, f.n};
    const Vec3 t0[3] = {c[0], c[1], c[2]}, t1[3] = {c[0], c[2], c[3]};
    // the whole image on every face, upright seen from outside (c0 its bottom-left corner)
    const Vec2 q[4] = {{0, 1}, {1, 1}, {1, 0}, {0, 0}};
    const Vec2 q0[3] = {q[0], q[1], q[2]}, q1[3] = {q[0], q[2], q[3]};
    add_triangle(m, t0, nn, q0);
    add_triangle(m, t1, nn, q1);
  }
  return m;
}

MeshData make_sphere(float radius, int segments, int rings) {
  MeshData m = single_material();
  // U = ring (theta from +Y pole down), V = segment (phi from +Z towards +X): dTheta x dPhi is outward.
  grid(m, rings, segments,
       [&](int r, int s, Vec3& p, Vec3& n) {
         if (r == 0 || r == rings) {  // exact poles, identical for every segment
           n = {0, r == 0 ? 1.0f : -1.0f, 0};
         } else {
           float theta = kPi * float(r) / float(rings), phi = 2 * kPi * float(s % segments) / float(segments);
           n = {std::sin(theta) * std::sin(phi), std::cos(theta), std::sin(theta) * std::cos(phi)};
         }
         p = {radius * n.x, radius * n.y, radius * n.z};
       },
       // latitude-longitude: s with phi (from +Z towards +X), t from the +Y pole down
       [&](int r, int s) { return Vec2{float(s) / float(segments), float(r) / float(rings)}; }, true, true);
  return m;
}

MeshData make_torus(float major_radius, float minor_radius, int segments, int rings) {
  MeshData m = single_material();
  // U = angle around Y (from +Z towards +X), V = angle around the tube (outward, then up):
  // dU x dV is outward.
  grid(m, segments, rings,
       [&](int s, int r, Vec3& p, Vec3& n) {
         float u = 2 * kPi * float(s % segments) / float(segments), v = 2 * kPi * float(r % rings) / float(rings);
         Vec3 radial{std::sin(u), 0, std::cos(u)};
         n = {std::cos(v) * radial.x, std::sin(v), std::cos(v) * radial.z};
         p = {major_radius * radial.x + minor_radius * n.x, minor_radius * n.y,
              major_radius * radial.z + minor_radius * n.z};
       },
       // s around Y, t around the tube (from the outer equator, up first)
       [&](int s, int r) { return Vec2{float(s) / float(segments), float(r) / float(rings)}; }, false, false);
  return m;
}

}  // namespace strata
