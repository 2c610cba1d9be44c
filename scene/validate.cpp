// strata — the one validation of a Scene (scene.hpp: validate), used by the scene loader, the
// Renderer's constructor and, piece by piece (validate.hpp), the Renderer's edits.
#include "validate.hpp"

#include <charconv>
#include <cmath>
#include <cstdint>
#include <glm/glm.hpp>
#include <glm/gtc/matrix_transform.hpp>

#include "strata/environment.hpp"
#include "strata/error.hpp"
#include "shared.h"

namespace strata {
namespace detail {
namespace {

// The shortest text that reads back as the same float ("0.6", not "0.600000024").
std::string fmt(float v) {
  char buf[32];
  auto r = std::to_chars(buf, buf + sizeof buf, v);
  return std::string(buf, r.ptr);
}

std::string fmt(const Vec3& v) {
  std::string s = "[";
  s += fmt(v.x);
  s += ", ";
  s += fmt(v.y);
  s += ", ";
  s += fmt(v.z);
  s += "]";
  return s;
}

[[noreturn]] void fail(const std::string& where, const std::string& field, const std::string& what) {
  std::string msg = where + (field.empty() ? "" : "." + field) + " " + what;
  for (char& c : msg)
    if (c == '\n') c = ' ';
  throw Error(msg, ErrorKind::BadInput);
}

bool finite(const Vec3& v) { return std::isfinite(v.x) && std::isfinite(v.y) && std::isfinite(v.z); }
glm::dvec3 d3(const Vec3& v) { return {v.x, v.y, v.z}; }

void finite_vec(const Vec3& v, const std::string& where, const std::string& field) {
  if (!finite(v)) fail(where, field, "must be finite, got " + fmt(v));
}

void colour(const Vec3& c, const std::string& where, const std::string& field) {
  if (!finite(c) || c.x < 0 || c.y < 0 || c.z < 0) fail(where, field, "must be finite and non-negative, got " + fmt(c));
}

void in_unit(float v, const std::string& where, const std::string& field) {
  if (!(v >= 0 && v <= 1)) fail(where, field, "must be in [0, 1], got " + fmt(v));
}

void non_negative(float v, const std::string& where, const std::string& field) {
  if (!(std::isfinite(v) && v >= 0)) fail(where, field, "must be finite and >= 0, got " + fmt(v));
}

std::string indexed(const std::string& name, size_t i) { return name + "[" + std::to_string(i) + "]"; }

}  // namespace

void check_camera(const Camera& c, const std::string& where) {
  finite_vec(c.eye, where, "eye");
  finite_vec(c.target, where, "target");
  finite_vec(c.up, where, "up");
  if (!(c.fov_y_deg > 0 && c.fov_y_deg < 180)) fail(where, "fov_y_deg", "must be in (0, 180), got " + fmt(c.fov_y_deg));
  if (!(std::isfinite(c.near) && c.near > 0)) fail(where, "near", "must be finite and > 0, got " + fmt(c.near));
  if (!(std::isfinite(c.far) && c.far > c.near))
    fail(where, "far", "must be finite and greater than near, got near " + fmt(c.near) + ", far " + fmt(c.far));
  const glm::dvec3 up = d3(c.up), dir = d3(c.target) - d3(c.eye);
  if (glm::length(up) == 0.0) fail(where, "up", "must not be the zero vector");
  if (glm::length(dir) == 0.0) fail(where, "target", "must differ from eye, both " + fmt(c.eye));
  if (glm::length(glm::cross(glm::normalize(up), glm::normalize(dir))) < 1e-6)
    fail(where, "up", "must not be parallel to the view direction (target - eye), got up " + fmt(c.up));
  // The view-projection as strata computes it (double, rounded to float) must be finite at every
  // image shape strata renders: extreme eyes, targets, near or far planes overflow a float.
  const glm::dmat4 view = glm::lookAt(d3(c.eye), d3(c.target), up);
  for (double aspect : {double(ST_MAX_IMAGE_SIDE), 1.0 / double(ST_MAX_IMAGE_SIDE)}) {
    glm::mat4 m(glm::perspective(glm::radians(double(c.fov_y_deg)), aspect, double(c.near), double(c.far)) * view);
    for (int i = 0; i < 16; ++i)
      if (!std::isfinite(m[i / 4][i % 4]))
        fail(where, "", "view-projection overflows a float (eye " + fmt(c.eye) + ", target " + fmt(c.target) +
                            ", near " + fmt(c.near) + ", far " + fmt(c.far) + ", fov_y_deg " + fmt(c.fov_y_deg) + ")");
  }
}

void check_material(const Material& m, const std::string& where) {
  if (m.model != ShadingModel::Unlit && m.model != ShadingModel::Phong)
    fail(where, "model", "must be Unlit or Phong, got " + std::to_string(uint32_t(m.model)));
  colour(m.color, where, "color");
  in_unit(m.alpha, where, "alpha");
  in_unit(m.reflectivity, where, "reflectivity");
  in_unit(m.transmittance.x, where, "transmittance.r");
  in_unit(m.transmittance.y, where, "transmittance.g");
  in_unit(m.transmittance.z, where, "transmittance.b");
  non_negative(m.ambient, where, "ambient");
  non_negative(m.diffuse, where, "diffuse");
  non_negative(m.specular, where, "specular");
  non_negative(m.shininess, where, "shininess");
  if (!(std::isfinite(m.alpha_cutoff) && m.alpha_cutoff <= 1))
    fail(where, "alpha_cutoff", "must be finite and <= 1 (< 0: no alpha test), got " + fmt(m.alpha_cutoff));
  if (m.texture < -1) fail(where, "texture", "must be -1 (none) or a texture index, got " + std::to_string(m.texture));
  in_unit(m.roughness, where, "roughness");
  if (!(std::isfinite(m.f0.x) && std::isfinite(m.f0.y) && std::isfinite(m.f0.z)) ||
      (m.has_f0() && !(m.f0.x <= 1 && m.f0.y >= 0 && m.f0.y <= 1 && m.f0.z >= 0 && m.f0.z <= 1)))
    fail(where, "f0", "must be in [0, 1] per channel (or negative in f0.x: none), got " + fmt(m.f0));
}

void check_material_texture(const Material& m, const Scene& s, const std::string& where) {
  if (m.texture >= 0 && size_t(m.texture) >= s.textures.size())
    fail(where, "texture", "is " + std::to_string(m.texture) + ", but the scene has " +
                               std::to_string(s.textures.size()) + " textures");
}

void check_texture(const Texture& t, const std::string& where) {
  if (t.width < 1 || t.height < 1 || t.width > ST_MAX_TEXTURE_SIDE || t.height > ST_MAX_TEXTURE_SIDE)
    fail(where, "width", "and height must be in [1, " + std::to_string(ST_MAX_TEXTURE_SIDE) + "], got " +
                             std::to_string(t.width) + "x" + std::to_string(t.height));
  if (t.rgba.size() != 4 * t.texel_count())
    fail(where, "rgba", "has " + std::to_string(t.rgba.size()) + " bytes, want 4 per texel (" +
                            std::to_string(4 * t.texel_count()) + ")");
  for (TextureWrap w : {t.wrap_s, t.wrap_t})
    if (w != TextureWrap::Repeat && w != TextureWrap::ClampToEdge && w != TextureWrap::MirroredRepeat)
      fail(where, "wrap_s", "and wrap_t must be Repeat, ClampToEdge or MirroredRepeat, got " +
                                std::to_string(uint32_t(w)));
}

void check_light(const Light& l, const std::string& where) {
  if (l.type != LightType::Directional && l.type != LightType::Point)
    fail(where, "type", "must be Directional or Point, got " + std::to_string(uint32_t(l.type)));
  colour(l.color, where, "color");
  if (l.type == LightType::Directional) {
    if (!finite(l.direction) || (l.direction.x == 0 && l.direction.y == 0 && l.direction.z == 0))
      fail(where, "direction", "must be finite and non-zero, got " + fmt(l.direction));
  } else {
    finite_vec(l.position, where, "position");
  }
}

void check_mirror(const Mirror& mr, const Scene& s, const std::string& where) {
  if (mr.object >= s.objects.size())
    fail(where, "object", "is " + std::to_string(mr.object) + ", but the scene has " + std::to_string(s.objects.size()) +
                              " objects");
  if (s.objects[mr.object].triangle_count == 0)
    fail(where, "object", "is object " + std::to_string(mr.object) + ", which has no triangles");
  finite_vec(mr.point, where, "point");
  const double len = glm::length(d3(mr.normal));
  if (!finite(mr.normal) || !(std::abs(len - 1.0) <= 1e-3))
    fail(where, "normal", "must be a finite unit vector, got " + fmt(mr.normal));
  in_unit(mr.reflectivity, where, "reflectivity");
  in_unit(mr.roughness, where, "roughness");
}

Vec3 mean_of(const Vec3* v, size_t count) {
  glm::dvec3 sum(0.0);
  for (size_t i = 0; i < count; ++i) sum += d3(v[i]);
  if (!count) return {};
  glm::vec3 c(sum / double(count));
  return {c.x, c.y, c.z};
}

Vec3 object_centre(const Scene& sc, const Object& o) {
  return mean_of(sc.positions.data() + 3 * size_t(o.first_triangle), 3 * size_t(o.triangle_count));
}

void check_capture(const Environment& e, const Vec3& centre, const std::string& where) {
  if (!e.box || e.capture_set) return;
  // The capture point is the dynamic object's centre (without a dynamic map, the box's centre).
  if (!e.dynamic) return;
  const Vec3 &p = centre, &lo = e.box_min, &hi = e.box_max;
  if (!(p.x > lo.x && p.x < hi.x && p.y > lo.y && p.y < hi.y && p.z > lo.z && p.z < hi.z))
    fail(where, "dynamic_object", "(its centre " + fmt(p) + " is the capture point) must lie inside the box " + fmt(lo) +
                                      " .. " + fmt(hi) + ", or set capture");
}

void check_environment(const Environment& e, const Scene& s, const std::string& where) {
  if (!e.present) return;  // nothing of it is used
  if (!(std::isfinite(e.intensity) && e.intensity >= 0 && e.intensity <= 1e6))
    fail(where, "intensity", "must be in [0, 1e6], got " + fmt(e.intensity));
  if (e.dynamic) {
    if (e.dynamic_object >= s.objects.size())
      fail(where, "dynamic_object", "is " + std::to_string(e.dynamic_object) + ", but the scene has " +
                                        std::to_string(s.objects.size()) + " objects");
    if (e.dynamic_size < 4 || e.dynamic_size > 2048)
      fail(where, "dynamic_size", "must be in [4, 2048], got " + std::to_string(e.dynamic_size));
  }
  const EnvironmentMap& m = e.map;
  if (!e.dynamic || !m.rgba.empty()) {  // a dynamic map is rendered on the first frame
    strata::validate(m, where + ".map");  // strata/environment.hpp: kind, sizes, texel count
    if (e.dynamic && m.kind != EnvironmentMap::Cube) fail(where, "map.kind", "must be Cube for a dynamic map");
    for (size_t i = 0; i < m.rgba.size(); ++i)
      if (!std::isfinite(m.rgba[i])) fail(where, indexed("map.rgba", i), "must be finite, got " + fmt(m.rgba[i]));
  }
  if (e.box) {
    finite_vec(e.box_min, where, "box_min");
    finite_vec(e.box_max, where, "box_max");
    if (!(e.box_min.x < e.box_max.x && e.box_min.y < e.box_max.y && e.box_min.z < e.box_max.z))
      fail(where, "box_max", "must exceed box_min on every axis, got " + fmt(e.box_min) + " .. " + fmt(e.box_max));
  }
  if (e.capture_set) {
    if (!e.box && !e.dynamic) fail(where, "capture_set", "is only for a box or a dynamic map");
    finite_vec(e.capture, where, "capture");
    const Vec3 &p = e.capture, &lo = e.box_min, &hi = e.box_max;
    if (e.box && !(p.x > lo.x && p.x < hi.x && p.y > lo.y && p.y < hi.y && p.z > lo.z && p.z < hi.z))
      fail(where, "capture", "must lie inside the box " + fmt(lo) + " .. " + fmt(hi) + ", got " + fmt(p));
  } else if (e.dynamic) {
    const Vec3 c = object_centre(s, s.objects[e.dynamic_object]);
    if (!finite(c))
      fail(where, "dynamic_object", "has a non-finite vertex, so its centre (the capture point) is not finite; set capture");
    check_capture(e, c, where);
  }
}

}  // namespace detail

void validate(const Scene& s) {
  const std::string at = s.source + ": ";
  auto fail = [&](const std::string& field, const std::string& what) { detail::fail(at + field, "", what); };
  if (s.width < 1 || s.height < 1 || s.width > ST_MAX_IMAGE_SIDE || s.height > ST_MAX_IMAGE_SIDE)
    fail("width", "and height must be in [1, " + std::to_string(ST_MAX_IMAGE_SIDE) + "], got " + std::to_string(s.width) +
                      "x" + std::to_string(s.height));
  const Vec4& bg = s.background;
  if (!(std::isfinite(bg.x) && std::isfinite(bg.y) && std::isfinite(bg.z) && bg.x >= 0 && bg.y >= 0 && bg.z >= 0 &&
        bg.w >= 0 && bg.w <= 1))
    fail("background", "must be finite, non-negative, with alpha in [0, 1], got [" + detail::fmt(bg.x) + ", " +
                           detail::fmt(bg.y) + ", " + detail::fmt(bg.z) + ", " + detail::fmt(bg.w) + "]");
  detail::check_camera(s.camera, at + "camera");

  const size_t n = s.triangle_material.size();
  if (n > ST_MAX_KEY_IDS)
    fail("triangle_material", "has " + std::to_string(n) + " triangles; the limit is " + std::to_string(ST_MAX_KEY_IDS));
  if (s.positions.size() != 3 * n)
    fail("positions", "has " + std::to_string(s.positions.size()) + " entries, want 3 per triangle (" +
                          std::to_string(3 * n) + " for the " + std::to_string(n) + " of triangle_material)");
  if (s.normals.size() != 3 * n)
    fail("normals", "has " + std::to_string(s.normals.size()) + " entries, want 3 per triangle (" +
                        std::to_string(3 * n) + " for the " + std::to_string(n) + " of triangle_material)");
  for (size_t t = 0; t < n; ++t)
    if (s.triangle_material[t] >= s.materials.size())
      fail(detail::indexed("triangle_material", t), "is " + std::to_string(s.triangle_material[t]) +
                                                        ", but the scene has " + std::to_string(s.materials.size()) +
                                                        " materials");
  // Positions may be non-finite: such a triangle is dropped and counted (FrameStats::nan).
  // Normals may not: shading would spread the NaN over the pixel.
  for (size_t v = 0; v < s.normals.size(); ++v)
    if (!detail::finite(s.normals[v])) fail(detail::indexed("normals", v), "must be finite, got " + detail::fmt(s.normals[v]));

  if (!s.uvs.empty() && s.uvs.size() != 3 * n)
    fail("uvs", "has " + std::to_string(s.uvs.size()) + " entries, want none or 3 per triangle (" +
                    std::to_string(3 * n) + " for the " + std::to_string(n) + " of triangle_material)");
  for (size_t v = 0; v < s.uvs.size(); ++v)
    if (!(std::isfinite(s.uvs[v].x) && std::isfinite(s.uvs[v].y)))
      fail(detail::indexed("uvs", v), "must be finite, got [" + detail::fmt(s.uvs[v].x) + ", " +
                                          detail::fmt(s.uvs[v].y) + "]");
  for (size_t i = 0; i < s.textures.size(); ++i) detail::check_texture(s.textures[i], at + detail::indexed("textures", i));
  for (size_t i = 0; i < s.materials.size(); ++i) {
    detail::check_material(s.materials[i], at + detail::indexed("materials", i));
    detail::check_material_texture(s.materials[i], s, at + detail::indexed("materials", i));
  }
  for (size_t i = 0; i < s.lights.size(); ++i) detail::check_light(s.lights[i], at + detail::indexed("lights", i));
  for (size_t i = 0; i < s.objects.size(); ++i) {
    const Object& o = s.objects[i];
    const std::string field = detail::indexed("objects", i);
    if (o.first_triangle > n)
      fail(field + ".first_triangle", "is " + std::to_string(o.first_triangle) + ", past the scene's " +
                                          std::to_string(n) + " triangles");
    if (uint64_t(o.first_triangle) + o.triangle_count > n)
      fail(field + ".triangle_count", "is " + std::to_string(o.triangle_count) + ": triangles " +
                                          std::to_string(o.first_triangle) + " .. " +
                                          std::to_string(uint64_t(o.first_triangle) + o.triangle_count - 1) +
                                          " run past the scene's " + std::to_string(n) + " triangles");
  }
  for (size_t i = 0; i < s.mirrors.size(); ++i) detail::check_mirror(s.mirrors[i], s, at + detail::indexed("mirrors", i));
  detail::check_environment(s.environment, s, at + "environment");
}

}  // namespace strata
