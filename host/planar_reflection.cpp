#include "planar_reflection.hpp"

#include <glm/gtc/type_ptr.hpp>

#include "strata/reflection.hpp"

namespace strata {

std::array<double, 16> reflection_matrix(const Vec3& normal, const Vec3& point) {
  glm::dvec3 n = glm::normalize(glm::dvec3(normal.x, normal.y, normal.z));
  double d = glm::dot(n, glm::dvec3(point.x, point.y, point.z));
  std::array<double, 16> m{};
  for (int c = 0; c < 3; ++c)
    for (int r = 0; r < 3; ++r) m[size_t(c * 4 + r)] = (r == c ? 1.0 : 0.0) - 2.0 * n[r] * n[c];
  for (int r = 0; r < 3; ++r) m[size_t(12 + r)] = 2.0 * d * n[r];
  m[15] = 1.0;
  return m;
}

}  // namespace strata

namespace strata::detail {

namespace {
constexpr size_t kLocal = 64;
}

void planar_reflections(Pipeline& p, const glm::mat4& vp, int width, int height, bool stencil, FrameStats& s) {
  Runtime& rt = p.runtime();
  const Scene& sc = p.scene();
  cl_uint pixels = cl_uint(size_t(width) * size_t(height));
  for (const Mirror& mr : sc.mirrors) {
    // a mirror reflects on its front only: with the eye behind its plane (or in it) there is no
    // reflected pass, and the reflector keeps its own shaded colour
    glm::dvec3 front(mr.normal.x, mr.normal.y, mr.normal.z), viewer(sc.camera.eye.x, sc.camera.eye.y, sc.camera.eye.z);
    if (!(glm::dot(front, viewer - glm::dvec3(mr.point.x, mr.point.y, mr.point.z)) > 0)) continue;
    const Object& obj = sc.objects[mr.object];
    cl::Kernel ks = rt.kernel("mirror_stencil");
    set_args(ks, pixels, rt.buffer("nearest_key", 0), p.primitive_of_key_buffer(), obj.first_triangle,
             obj.triangle_count, rt.buffer("mirror.stencil", pixels));
    rt.launch("mirror.stencil", ks, pixels, kLocal);

    glm::dmat4 m = glm::make_mat4(reflection_matrix(mr.normal, mr.point).data());
    glm::dmat4 vpm = glm::dmat4(vp) * m;
    // keep the original geometry on the viewer's side: n·x − n·p ≥ 0, as a plane in clip space
    glm::dvec3 n(mr.normal.x, mr.normal.y, mr.normal.z);
    glm::dvec4 plane(n, -glm::dot(n, glm::dvec3(mr.point.x, mr.point.y, mr.point.z)));
    glm::dvec4 clip_plane = glm::transpose(glm::inverse(vpm)) * plane;
    StSetupParams sp{};
    sp.clip_x = float(clip_plane.x);
    sp.clip_y = float(clip_plane.y);
    sp.clip_z = float(clip_plane.z);
    sp.clip_w = float(clip_plane.w);
    sp.user_clip = 1;
    sp.flip_winding = 1;
    sp.skip_first = obj.first_triangle;
    sp.skip_count = obj.triangle_count;
    glm::dvec4 eye = m * glm::dvec4(sc.camera.eye.x, sc.camera.eye.y, sc.camera.eye.z, 1.0);
    p.set_shading_eye(glm::vec3(eye));
    auto g = p.setup_and_bin(glm::mat4(vpm), width, height, sp);
    p.raster_layer(g, opaque_layer(true, stencil), "raster.reflected", "mirror.image", "mirror.key", "mirror.stencil");
    p.reset_shading_eye();

    // where nothing is reflected: a static environment in the reflected direction (a dynamic
    // one is the scene itself, which the reflected pass has drawn), else the background
    Pipeline::EnvironmentView env = p.environment_view();
    if (sc.environment.dynamic) env.kind = ST_ENV_NONE;
    glm::mat4 inv = glm::mat4(glm::inverse(glm::dmat4(vp)));
    cl_float16 inv_vp;
    for (int i = 0; i < 16; ++i) inv_vp.s[i] = inv[i / 4][i % 4];
    cl_float4 eye4{{sc.camera.eye.x, sc.camera.eye.y, sc.camera.eye.z, 1.0f}};
    glm::dvec3 nn = glm::normalize(n);
    cl_float4 plane4{{float(nn.x), float(nn.y), float(nn.z),
                      float(-glm::dot(nn, glm::dvec3(mr.point.x, mr.point.y, mr.point.z)))}};
    cl::Kernel kb = rt.kernel("mirror_blend");
    set_args(kb, pixels, cl_int(width), cl_int(height), rt.buffer("image", 0), rt.buffer("mirror.image", 0),
             rt.buffer("mirror.stencil", 0), rt.buffer("nearest_key", 0), rt.buffer("mirror.key", 0), mr.reflectivity,
             cl_uint(stencil ? 1 : 0), *env.buffer, cl_uint(env.kind), cl_int(env.width), cl_int(env.height),
             env.intensity, inv_vp, eye4, plane4);
    rt.launch("mirror.blend", kb, pixels, kLocal);
    s.passes += 1;
  }
}

}  // namespace strata::detail
