#include "planar_reflection.hpp"

#include <algorithm>
#include <deque>
#include <string>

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

glm::dvec3 d3(const Vec3& v) { return {v.x, v.y, v.z}; }

// One view of the frame: the camera's (level 0) or one seen in a mirror.
struct View {
  glm::dmat4 vp{1.0};
  glm::dvec3 eye{0.0};
  int level = 0;
  double weight = 1.0;        // the product of the reflectivities on the way here
  int reflector = -1;         // the mirror this view is reflected in
  glm::dvec4 plane{0.0};      // its plane (unit n, −n·p): what is kept, and where misses start
  bool flip = false;          // an odd number of reflections
  const cl::Buffer* tile_mask = nullptr;
};

// A frame's reflection work; the per-view mirror weights' device copies are kept until the frame
// is done, as the queued passes read them.
struct Frame {
  Pipeline& p;
  const RenderOptions& o;
  RenderingMethod& method;
  int width, height;
  size_t pixels;
  std::deque<cl::Buffer> weight_buffers;
  FrameStats& stats;
  uint32_t reflected_passes = 0;
};

// What kernels/planar_reflection.cl view_miss needs to see what reflected view `c` misses: the
// environment (none for a dynamic one: the scene itself, which the view has drawn), the view's
// inverse clip matrix and eye, and its mirror's plane.
struct ViewMiss {
  DeviceScene::EnvironmentView env;
  cl_float16 inv_vp;
  cl_float4 eye, plane;
};

ViewMiss view_miss(const Pipeline& p, const View& c) {
  ViewMiss m{p.device_scene().environment_view(), {}, {}, {}};
  if (p.scene().environment.dynamic) m.env.kind = ST_ENV_NONE;
  glm::mat4 inv = glm::mat4(glm::inverse(c.vp));  // its rays are the reflected ones
  for (int i = 0; i < 16; ++i) m.inv_vp.s[i] = inv[i / 4][i % 4];
  m.eye = {{float(c.eye.x), float(c.eye.y), float(c.eye.z), 1.0f}};
  m.plane = {{float(c.plane.x), float(c.plane.y), float(c.plane.z), float(c.plane.w)}};
  return m;
}

StSetupParams setup_params(const Scene& sc, const View& v) {
  StSetupParams sp{};
  if (v.reflector >= 0) {
    glm::dvec4 clip = glm::transpose(glm::inverse(v.vp)) * v.plane;  // the plane in clip space
    sp.clip_x = float(clip.x);
    sp.clip_y = float(clip.y);
    sp.clip_z = float(clip.z);
    sp.clip_w = float(clip.w);
    sp.user_clip = 1;
    const Object& obj = sc.objects[sc.mirrors[size_t(v.reflector)].object];
    sp.skip_first = obj.first_triangle;
    sp.skip_count = obj.triangle_count;
  }
  sp.flip_winding = v.flip ? 1 : 0;
  return sp;
}

View reflected(const Scene& sc, const View& v, uint32_t m) {
  const Mirror& mr = sc.mirrors[m];
  glm::dmat4 M = glm::make_mat4(reflection_matrix(mr.normal, mr.point).data());
  glm::dvec3 n = glm::normalize(d3(mr.normal));
  View c;
  c.vp = v.vp * M;
  c.eye = glm::dvec3(M * glm::dvec4(v.eye, 1.0));
  c.level = v.level + 1;
  c.weight = v.weight * double(mr.reflectivity);
  c.reflector = int(m);
  c.plane = glm::dvec4(n, -glm::dot(n, d3(mr.point)));
  c.flip = !v.flip;
  return c;
}

// The reflection image of view `c`'s mirror: what "image" holds after its pass, over what it
// misses (kernels/planar_reflection.cl reflection_resolve), into `out` at mirror `m`'s place.
void resolve_reflection(Frame& f, const View& c, uint32_t m, cl::Buffer& out) {
  Pipeline& p = f.p;
  Runtime& rt = p.runtime();
  const ViewMiss miss = view_miss(p, c);
  const Vec4& bg = p.scene().background;
  cl_float4 background{{bg.x * bg.w, bg.y * bg.w, bg.z * bg.w, bg.w}};
  cl::Kernel k = rt.kernel("reflection_resolve");
  const cl_uint tiles_x = cl_uint(f.width + ST_TILE - 1) / ST_TILE, tiles_y = cl_uint(f.height + ST_TILE - 1) / ST_TILE;
  const cl_uint tiles = tiles_x * tiles_y;
  set_args(k, tiles, tiles_x, cl_int(f.width), cl_int(f.height), *c.tile_mask, p.image(), out,
           cl_ulong(size_t(m) * f.pixels), background, *miss.env.buffer, cl_uint(miss.env.kind),
           cl_int(miss.env.width), cl_int(miss.env.height), miss.env.intensity, miss.inv_vp, miss.eye, miss.plane);
  rt.launch("mirror.resolve", k, tiles, kLocalTile);
}

// Renders view `v` into "image": its mirrors' reflections first (each a view one level down),
// then the view itself with every mirror fragment taking its reflection.
void render_view(Frame& f, const View& v, FrameStats& s, Pipeline::Geometry* geometry) {
  Pipeline& p = f.p;
  Runtime& rt = p.runtime();
  const Scene& sc = p.scene();
  const size_t mirrors = sc.mirrors.size();
  Pipeline::ViewState state;
  state.has_eye = v.level > 0;
  state.eye = glm::vec3(v.eye);
  state.transparent_background = v.level > 0;
  state.tile_mask = v.tile_mask;
  std::vector<float> weight(std::max<size_t>(mirrors, 1), 0.0f);
  cl::Buffer* images = nullptr;
  if (v.level < f.o.reflection_depth) {
    for (uint32_t m = 0; m < mirrors; ++m) {
      const Mirror& mr = sc.mirrors[m];
      if (int(m) == v.reflector || !(mr.reflectivity > 0)) continue;
      if (f.o.tolerance > 0 && v.weight * double(mr.reflectivity) < double(f.o.tolerance)) continue;
      // a mirror reflects on its front only: seen from behind (or edge-on) it shows its own colour
      if (!(glm::dot(glm::normalize(d3(mr.normal)), v.eye - d3(mr.point)) > 0)) continue;
      // the tiles the mirror covers in this view: its own triangles set up and binned alone
      DeviceBuffer& mask = p.reflection_buffers().tile_mask(size_t(v.level) + 1);
      Pipeline::Geometry cover;
      {
        Pipeline::ViewScope scope(p, state);
        StSetupParams sp = setup_params(sc, v);
        const Object& obj = sc.objects[mr.object];
        sp.keep_first = obj.first_triangle;
        sp.keep_count = obj.triangle_count;  // validated: a mirror's object has triangles
        cover = p.setup_and_bin(glm::mat4(v.vp), f.width, f.height, sp);
        if (cover.bin_entries == 0) continue;  // not in view: costs nothing more
        cl::Kernel k = rt.kernel("mirror_tile_mask");
        set_args(k, cl_uint(cover.tiles), p.tile_start(), mask.ensure(rt, cover.tiles));
        rt.launch("mirror.tiles", k, cover.tiles, kLocal1D);
      }
      View c = reflected(sc, v, m);
      c.tile_mask = &mask.get(rt);
      FrameStats cs;
      render_view(f, c, cs, nullptr);
      f.reflected_passes += 1;
      f.stats.reflection_levels = std::max<uint32_t>(f.stats.reflection_levels, uint32_t(c.level));
      f.stats.passes += cs.passes;
      images = &p.reflection_buffers().level_images(size_t(v.level)).ensure(rt, mirrors * f.pixels * sizeof(cl_float4));
      resolve_reflection(f, c, m, *images);
      weight[m] = mr.reflectivity;
    }
  }
  if (images) {
    cl_int err = CL_SUCCESS;
    f.weight_buffers.emplace_back(rt.context(), CL_MEM_READ_ONLY | CL_MEM_COPY_HOST_PTR,
                                  weight.size() * sizeof(float), weight.data(), &err);
    cl_check(err, "clCreateBuffer(mirror weights)");
    state.mirror_weight = &f.weight_buffers.back();
    state.mirror_images = images;
  }
  Pipeline::ViewScope scope(p, state);
  Pipeline::Geometry g = p.setup_and_bin(glm::mat4(v.vp), f.width, f.height, setup_params(sc, v));
  uint32_t before = s.passes;
  s.passes = 0;
  f.method.render(p, g, f.o, s);
  s.passes += before;
  if (geometry) *geometry = g;
}

}  // namespace

void render_frame(Pipeline& p, const glm::mat4& vp, int width, int height, const RenderOptions& options,
                  FrameStats& stats, RenderingMethod& method, Pipeline::Geometry& main_geometry) {
  RenderOptions o = options;
  if (!options.mirrors) o.reflection_depth = 0;
  Frame f{p, o, method, width, height, size_t(width) * size_t(height), {}, stats};
  View v;
  v.vp = glm::dmat4(vp);
  v.eye = d3(p.scene().camera.eye);
  render_view(f, v, stats, &main_geometry);
  stats.reflection_passes = f.reflected_passes;
}

void unmasked_reflections(Pipeline& p, const glm::mat4& vp, int width, int height, FrameStats& s) {
  Runtime& rt = p.runtime();
  const Scene& sc = p.scene();
  cl_uint pixels = cl_uint(size_t(width) * size_t(height));
  for (const Mirror& mr : sc.mirrors) {
    glm::dvec3 front(mr.normal.x, mr.normal.y, mr.normal.z), viewer = d3(sc.camera.eye);
    if (!(glm::dot(front, viewer - d3(mr.point)) > 0)) continue;
    const Object& obj = sc.objects[mr.object];
    Pipeline::ReflectionBuffers& rb = p.reflection_buffers();
    cl::Buffer& stencil = rb.stencil.ensure(rt, pixels);
    cl::Kernel ks = rt.kernel("mirror_stencil");
    set_args(ks, pixels, p.nearest_keys(), p.device_scene().primitive_of_key_buffer(), obj.first_triangle,
             obj.triangle_count, stencil);
    rt.launch("mirror.stencil", ks, pixels, kLocal1D);

    View camera;
    camera.vp = glm::dmat4(vp);
    camera.eye = viewer;
    View c = reflected(sc, camera, uint32_t(&mr - sc.mirrors.data()));
    Pipeline::ViewState state;
    state.has_eye = true;
    state.eye = glm::vec3(c.eye);
    {
      Pipeline::ViewScope scope(p, state);
      auto g = p.setup_and_bin(glm::mat4(c.vp), width, height, setup_params(sc, c));
      Pipeline::LayerTargets to;
      to.image = &rb.image.ensure(rt, g.pixels() * sizeof(cl_float4));
      to.keys = &rb.keys.ensure(rt, g.pixels() * sizeof(uint64_t));
      p.raster_layer(g, layer_params(ST_PEEL_NONE, ST_STIPPLE_NONE, ST_RESOLVE_OPAQUE, true), "raster.reflected", to);
    }
    // where nothing is reflected: what the reflected view misses, as in the masked path
    const ViewMiss miss = view_miss(p, c);
    cl::Kernel kb = rt.kernel("mirror_blend");
    set_args(kb, pixels, cl_int(width), cl_int(height), p.image(), rb.image.get(rt), stencil, p.nearest_keys(),
             rb.keys.get(rt), mr.reflectivity, *miss.env.buffer, cl_uint(miss.env.kind), cl_int(miss.env.width),
             cl_int(miss.env.height), miss.env.intensity, miss.inv_vp, miss.eye, miss.plane);
    rt.launch("mirror.blend", kb, pixels, kLocal1D);
    s.passes += 1;
  }
}

}  // namespace strata::detail
