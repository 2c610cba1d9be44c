// strata — placing an object (Renderer::set_object_transform) on the host.
#include "scene_edit.hpp"

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <glm/glm.hpp>
#include <string>

#include "strata/error.hpp"
#include "validate.hpp"

namespace strata::detail {
namespace {

bool finite(const Vec3& v) { return std::isfinite(v.x) && std::isfinite(v.y) && std::isfinite(v.z); }

[[noreturn]] void refuse(const std::string& what) { throw Error("set_object_transform: " + what, ErrorKind::BadInput); }

}  // namespace

PlacedObject place_object(const Scene& sc, const std::vector<Vec3>& original_positions,
                          const std::vector<Vec3>& original_normals, const std::vector<Mirror>& original_mirrors,
                          uint32_t object, const std::array<float, 16>& m) {
  if (object >= sc.objects.size())
    refuse("object is " + std::to_string(object) + ", but the scene has " + std::to_string(sc.objects.size()) +
           " objects");
  for (float v : m)
    if (!std::isfinite(v)) refuse("the matrix has a non-finite entry");
  glm::dmat4 t;
  for (int i = 0; i < 16; ++i) t[i / 4][i % 4] = m[size_t(i)];
  if (t[0][3] != 0 || t[1][3] != 0 || t[2][3] != 0 || t[3][3] != 1)
    refuse("the matrix is not affine (its last row must be 0 0 0 1)");
  glm::dmat3 linear(t);
  double det = glm::determinant(linear);
  if (!(std::abs(det) > 1e-12)) refuse("the matrix is singular");
  glm::dmat3 normal_m = glm::transpose(glm::inverse(linear));
  const Object& o = sc.objects[object];
  size_t first = 3 * size_t(o.first_triangle), n = 3 * size_t(o.triangle_count);
  if (original_positions.size() < first + n || original_normals.size() < first + n)
    throw Error("internal: place_object needs the scene's original vertices", ErrorKind::Internal);
  PlacedObject out;
  out.positions.resize(n);
  out.normals.resize(n);
  for (size_t i = 0; i < n; ++i) {
    const Vec3& p = original_positions[first + i];
    const Vec3& q = original_normals[first + i];
    glm::dvec3 a = glm::dvec3(t * glm::dvec4(p.x, p.y, p.z, 1.0));
    glm::dvec3 b = normal_m * glm::dvec3(q.x, q.y, q.z);
    double len = glm::length(b);  // keep the given length (unit normals stay unit; identity is exact)
    if (len > 0) b *= glm::length(glm::dvec3(q.x, q.y, q.z)) / len;
    out.positions[i] = {float(a.x), float(a.y), float(a.z)};
    out.normals[i] = {float(b.x), float(b.y), float(b.z)};
    // A vertex given non-finite stays dropped (FrameStats::nan); a finite one must stay finite.
    if (finite(p) && !finite(out.positions[i]))
      refuse("the matrix takes vertex " + std::to_string(i % 3) + " of triangle " +
             std::to_string(o.first_triangle + i / 3) + " (object " + std::to_string(object) + ") beyond the float range");
    if (!finite(out.normals[i]))
      refuse("the matrix takes normal " + std::to_string(i % 3) + " of triangle " +
             std::to_string(o.first_triangle + i / 3) + " (object " + std::to_string(object) + ") beyond the float range");
  }
  // A mirror on this object moves with it (its plane as first given, transformed).
  for (size_t i = 0; i < original_mirrors.size(); ++i) {
    if (original_mirrors[i].object != object) continue;
    Mirror mi = original_mirrors[i];
    glm::dvec3 pt = glm::dvec3(t * glm::dvec4(mi.point.x, mi.point.y, mi.point.z, 1.0));
    glm::dvec3 nv = glm::normalize(normal_m * glm::dvec3(mi.normal.x, mi.normal.y, mi.normal.z));
    mi.point = {float(pt.x), float(pt.y), float(pt.z)};
    mi.normal = {float(nv.x), float(nv.y), float(nv.z)};
    if (!finite(mi.point) || !finite(mi.normal))
      refuse("the matrix takes mirror " + std::to_string(i) + "'s plane beyond the float range");
    out.mirrors.emplace_back(uint32_t(i), mi);
  }
  // A dynamic environment captured from its object's centre: the centre must stay in the box,
  // whether that object is this one or shares triangles with it.
  const Environment& env = sc.environment;
  const Object* d = env.present && env.dynamic && !env.capture_set && env.dynamic_object < sc.objects.size()
                        ? &sc.objects[env.dynamic_object]
                        : nullptr;
  if (d && 3 * size_t(d->first_triangle) < first + n && first < 3 * (size_t(d->first_triangle) + d->triangle_count)) {
    size_t d_first = 3 * size_t(d->first_triangle), d_n = 3 * size_t(d->triangle_count);
    std::vector<Vec3> placed(sc.positions.begin() + std::ptrdiff_t(d_first),
                             sc.positions.begin() + std::ptrdiff_t(d_first + d_n));
    for (size_t i = std::max(first, d_first); i < std::min(first + n, d_first + d_n); ++i)
      placed[i - d_first] = out.positions[i - first];
    Vec3 c = mean_of(placed.data(), placed.size());
    try {
      check_capture(env, c, "environment");
    } catch (const Error& e) {
      refuse(std::string("the object moves a dynamic environment's capture point out of its box: ") + e.what());
    }
  }
  return out;
}

}  // namespace strata::detail
