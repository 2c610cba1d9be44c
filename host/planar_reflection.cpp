#include "planar_reflection.hpp"

#include <algorithm>
#include <cmath>
#include <deque>
#include <string>

#include <glm/gtc/type_ptr.hpp>

#include "environment_map.hpp"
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
  float roughness = 0;        // its mirror's: a rough mirror's view covers the whole image
  const cl::Buffer* tile_mask = nullptr;  // the mirror's own tiles, where its reflection is read
};

// A frame's reflection work; the per-view mirror weights' device copies are kept until the frame
// is done, as the queued passes read them.
struct Frame {
  Pipeline& p;
  const RenderOptions& o;
  RenderingMethod& method;
  int width, height;
  size_t pixels;
  std::deque<cl::Buffer> weight_buffers;  // and rough mirrors' lobes
  FrameStats& stats;
  uint32_t reflected_passes = 0;
};

cl_float16 float16_of(const glm::dmat4& m) {
  cl_float16 out;
  for (int i = 0; i < 16; ++i) out.s[i] = float(m[i / 4][i % 4]);  // column-major: [c·4 + r]
  return out;
}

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
  m.inv_vp = float16_of(glm::inverse(c.vp));  // its rays are the reflected ones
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
  c.roughness = mr.roughness;
  return c;
}

// The samples of a rough mirror's lobe per pixel (kernels/planar_reflection.cl reflection_glossy):
// the filtered view's error against the ray tracer is flat from 16 to 128 (docs/reflections.md).
constexpr int kRoughMirrorSamples = 32;

// The lobe's half vectors around unit normal n: Hammersley points (i/N, radical inverse of i) of
// GGX(α = roughness²), each with D(h)(n·h), the pdf of h.
std::vector<cl_float4> ggx_half_vectors(const glm::dvec3& n, double roughness, int count) {
  const double alpha = roughness * roughness, a2 = std::max(alpha * alpha, 1e-16), pi = 3.14159265358979323846;
  const glm::dvec3 up = std::abs(n.z) < 0.999 ? glm::dvec3(0, 0, 1) : glm::dvec3(1, 0, 0);
  const glm::dvec3 tx = glm::normalize(glm::cross(up, n)), ty = glm::cross(n, tx);
  std::vector<cl_float4> out;
  for (int i = 0; i < count; ++i) {
    double x1 = double(i) / count, x2 = radical_inverse(uint32_t(i));
    double ct = std::sqrt((1.0 - x1) / (1.0 + (a2 - 1.0) * x1)), st = std::sqrt(std::max(0.0, 1.0 - ct * ct));
    double phi = 2.0 * pi * x2;
    glm::dvec3 h = glm::normalize(tx * (st * std::cos(phi)) + ty * (st * std::sin(phi)) + n * ct);
    double q = ct * ct * (a2 - 1.0) + 1.0, dh = a2 / (pi * q * q);
    out.push_back({{float(h.x), float(h.y), float(h.z), float(dh * ct)}});
  }
  return out;
}

// A rough mirror's reflection (kernels/planar_reflection.cl reflection_glossy): the mip pyramid
// of the reflected view's image, then the lobe filter over it and the nearest keys that
// render_view left in the reflection buffers' keys.
void resolve_rough_reflection(Frame& f, const View& c, uint32_t m, cl::Buffer& out, const ViewMiss& miss,
                              const cl_float4& background, cl_uint tiles, cl_uint tiles_x) {
  Pipeline& p = f.p;
  Runtime& rt = p.runtime();
  Pipeline::ReflectionBuffers& rb = p.reflection_buffers();
  std::vector<std::array<int, 3>> levels;  // texel offset in the pyramid, width, height (level ≥ 1)
  size_t texels = 0;
  for (int w = f.width, h = f.height; w > 1 || h > 1;) {
    w = (w + 1) / 2;
    h = (h + 1) / 2;
    levels.push_back({int(texels), w, h});
    texels += size_t(w) * size_t(h);
  }
  cl::Buffer& mips = rb.mips.ensure(rt, std::max<size_t>(texels, 1) * sizeof(cl_float4));
  cl::Kernel kd = rt.kernel("reflection_downsample");
  for (size_t l = 0; l < levels.size(); ++l) {
    const bool first = l == 0;
    const int sw = first ? f.width : levels[l - 1][1], sh = first ? f.height : levels[l - 1][2];
    set_args(kd, first ? p.image() : mips, cl_uint(first ? 0 : levels[l - 1][0]), cl_int(sw), cl_int(sh), mips,
             cl_uint(levels[l][0]), cl_int(levels[l][1]), cl_int(levels[l][2]));
    rt.launch("mirror.mips", kd, size_t(levels[l][1]) * size_t(levels[l][2]), kLocal1D);
  }
  std::vector<cl_float4> halves = ggx_half_vectors(glm::dvec3(c.plane), double(c.roughness), kRoughMirrorSamples);
  cl_int err = CL_SUCCESS;
  f.weight_buffers.emplace_back(rt.context(), CL_MEM_READ_ONLY | CL_MEM_COPY_HOST_PTR,
                                halves.size() * sizeof(cl_float4), halves.data(), &err);
  cl_check(err, "clCreateBuffer(mirror lobe)");
  cl::Kernel k = rt.kernel("reflection_glossy");
  set_args(k, tiles, tiles_x, cl_int(f.width), cl_int(f.height), *c.tile_mask, p.image(), mips,
           cl_int(levels.size() + 1), rb.keys.get(rt), out, cl_ulong(size_t(m) * f.pixels), background,
           *miss.env.buffer, cl_uint(miss.env.kind), cl_int(miss.env.width), cl_int(miss.env.height),
           miss.env.intensity, float16_of(c.vp), miss.inv_vp, miss.eye, miss.plane, c.roughness,
           f.weight_buffers.back(), cl_uint(kRoughMirrorSamples));
  rt.launch("mirror.glossy", k, size_t(tiles) * ST_TILE * ST_TILE, kLocal1D);
}

// The reflection image of view `c`'s mirror: what "image" holds after its pass, over what it
// misses (kernels/planar_reflection.cl reflection_resolve; a rough mirror's filtered by its lobe
// first), into `out` at mirror `m`'s place.
void resolve_reflection(Frame& f, const View& c, uint32_t m, cl::Buffer& out) {
  Pipeline& p = f.p;
  Runtime& rt = p.runtime();
  const ViewMiss miss = view_miss(p, c);
  const Vec4& bg = p.scene().background;
  cl_float4 background{{bg.x * bg.w, bg.y * bg.w, bg.z * bg.w, bg.w}};
  const cl_uint tiles_x = cl_uint(f.width + ST_TILE - 1) / ST_TILE, tiles_y = cl_uint(f.height + ST_TILE - 1) / ST_TILE;
  const cl_uint tiles = tiles_x * tiles_y;
  if (c.roughness > 0) return resolve_rough_reflection(f, c, m, out, miss, background, tiles, tiles_x);
  cl::Kernel k = rt.kernel("reflection_resolve");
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
  // a rough mirror's lobe reaches past the mirror's edges: its view is rendered everywhere
  state.tile_mask = v.roughness > 0 ? nullptr : v.tile_mask;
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
  if (v.roughness > 0) {  // the nearest reflected surface's distance per pixel, for the lobe's footprint
    Pipeline::ReflectionBuffers& rb = p.reflection_buffers();
    Pipeline::LayerTargets to;
    to.image = &rb.image.ensure(rt, g.pixels() * sizeof(cl_float4));
    to.keys = &rb.keys.ensure(rt, g.pixels() * sizeof(uint64_t));
    p.raster_layer(g, layer_params(ST_PEEL_NONE, ST_STIPPLE_NONE, ST_RESOLVE_OPAQUE, true), "mirror.depth", to);
    s.passes += 1;
  }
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
