// strata — the public entry points: Context, Renderer and the method registry.
#include "strata/renderer.hpp"

#include <algorithm>
#include <chrono>

#include "bsp_tree.hpp"
#include "methods.hpp"
#include "pipeline.hpp"
#include "planar_reflection.hpp"
#include "dynamic_cube_map.hpp"
#include "environment_map.hpp"
#include "raytrace.hpp"

namespace strata {

Context::Context(const std::string& device_spec) : runtime_(std::make_unique<detail::Runtime>(device_spec)) {}
Context::~Context() = default;
const DeviceInfo& Context::device() const { return runtime_->info(); }
double Context::program_build_ms() const { return runtime_->build_ms(); }

TimeSummary summarize(std::vector<double> v) {
  if (v.empty()) return {};
  std::sort(v.begin(), v.end());
  size_t n = v.size();
  return {n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]), v.front(), v.back()};
}

std::array<float, 16> view_projection(const Camera& camera, int width, int height) {
  glm::mat4 m = detail::view_projection(camera, width, height);
  std::array<float, 16> out{};
  for (int i = 0; i < 16; ++i) out[size_t(i)] = m[i / 4][i % 4];
  return out;
}

namespace {

void resolve_size(const Scene& scene, const RenderOptions& o, int& w, int& h) {
  w = o.width > 0 ? o.width : scene.width;
  h = o.height > 0 ? o.height : scene.height;
  if (w < 1 || h < 1 || w > ST_MAX_IMAGE_SIDE || h > ST_MAX_IMAGE_SIDE)
    throw Error("image size " + std::to_string(w) + "x" + std::to_string(h) + " is outside 1.." +
                std::to_string(ST_MAX_IMAGE_SIDE) + " per side");
}

glm::mat4 clip_matrix(const Scene& scene, const RenderOptions& o, int w, int h) {
  if (!o.use_view_projection) return detail::view_projection(scene.camera, w, h);
  glm::mat4 m;
  for (int i = 0; i < 16; ++i) m[i / 4][i % 4] = o.view_projection[i];
  return m;
}

void fill_geometry_stats(FrameStats& s, const detail::Pipeline::Geometry& g) {
  s.width = g.width;
  s.height = g.height;
  s.setup_triangles = g.setup_triangles;
  s.clipped = g.counters[ST_STAT_CLIPPED];
  s.culled = g.counters[ST_STAT_CULLED];
  s.degenerate = g.counters[ST_STAT_DEGENERATE];
  s.nan = g.counters[ST_STAT_NAN];
  s.bin_entries = g.bin_entries;
}

template <typename T>
std::vector<T> read_buffer(detail::Runtime& rt, const std::string& name, size_t count) {
  std::vector<T> v(count);
  if (count)
    detail::cl_check(rt.queue().enqueueReadBuffer(rt.buffer(name, 0), CL_TRUE, 0, count * sizeof(T), v.data()),
                     ("clEnqueueReadBuffer(" + name + ")").c_str());
  return v;
}

}  // namespace

Renderer::Renderer(Context& context, const Scene& scene)
    : pipeline_(std::make_unique<detail::Pipeline>(context.runtime(), scene)) {}
Renderer::~Renderer() = default;
double Renderer::upload_ms() const { return pipeline_->upload_ms(); }

Frame Renderer::render(const RenderOptions& options) {
  if (options.reflections != "raster" && options.reflections != "raytrace")
    throw Error("--reflections '" + options.reflections + "': expected raster or raytrace");
  if (options.reflections == "raytrace") {
    int rw = 0, rh = 0;
    resolve_size(pipeline_->scene(), options, rw, rh);
    return raytrace(options, rw, rh);
  }
  detail::check_method_options(options);
  detail::Runtime& rt = pipeline_->runtime();
  if (detail::uses_bsp(options.method) && !bsp_) bsp_ = detail::make_bsp_state(*pipeline_);  // one-time
  detail::Pipeline& p = *pipeline_;
  int w = 0, h = 0;
  resolve_size(p.scene(), options, w, h);
  rt.kernel("raster_layer");  // one-time program build stays out of the frame time
  const Environment& env = p.scene().environment;
  if (env.present && env.dynamic && env.map.rgba.empty()) {  // one-time: the scene is static
    const Object& o = p.scene().objects[env.dynamic_object];
    p.set_environment_map(detail::render_cube_map(p, p.object_centres()[env.dynamic_object], env.dynamic_size,
                                                  o.first_triangle, o.triangle_count));
  }
  p.use_environment(options.envmap);  // one-time per parameterization
  rt.take_stage_times();

  Frame f;
  auto t0 = std::chrono::steady_clock::now();
  glm::mat4 vp = clip_matrix(p.scene(), options, w, h);
  bool mirrors = options.mirrors && !p.scene().mirrors.empty();
  RenderOptions run = options;
  if (mirrors) {
    if (options.method != "opaque")
      throw Error("mirrors: method '" + options.method + "' does not render planar reflections yet (use opaque, or "
                  "turn mirrors off)");
    run.read_nearest_keys = true;  // the stencil masks come from the nearest fragments
  }
  auto g = p.setup_and_bin(vp, w, h);
  detail::run_method(p, g, run, f.stats, bsp_.get());
  if (mirrors) detail::planar_reflections(p, vp, w, h, options.stencil, f.stats);
  f.stats.stages = rt.take_stage_times();  // waits: the image is finished in device memory
  f.stats.frame_ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();

  f.stats.method = options.method;
  f.stats.device = rt.info().name;
  f.stats.triangles = p.scene().triangle_count();
  fill_geometry_stats(f.stats, g);
  f.stats.device_bytes = rt.peak_device_bytes() + p.scene_bytes();
  f.image.width = w;
  f.image.height = h;
  auto t1 = std::chrono::steady_clock::now();
  f.image.rgba = read_buffer<float>(rt, "image", size_t(w) * h * 4);
  if (options.read_nearest_keys) {
    if (options.method != "opaque" && options.method != "stipple")
      throw Error("read_nearest_keys: method '" + options.method + "' keeps no single nearest fragment");
    f.nearest_key = read_buffer<uint64_t>(rt, "nearest_key", size_t(w) * h);
  }
  f.stats.readback_ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t1).count();
  return f;
}

void Renderer::set_camera(const Camera& camera) { pipeline_->set_camera(camera); }

Frame Renderer::raytrace(const RenderOptions& options, int w, int h) {
  if (options.use_view_projection) throw Error("--reflections raytrace: renders the scene camera, not a given matrix");
  if (options.reflection_depth < 1 || options.reflection_depth > 64)
    throw Error("reflection depth must be in 1..64, got " + std::to_string(options.reflection_depth));
  if (!tracer_) {  // one-time: the BVH; a dynamic environment is the scene itself, traced exactly
    Scene traced = pipeline_->scene();
    if (traced.environment.dynamic) traced.environment = Environment{};
    tracer_ = std::make_unique<detail::RayTracer>(traced);
  }
  Frame f;
  auto t0 = std::chrono::steady_clock::now();
  detail::RaytraceOptions ro;
  ro.max_depth = options.reflection_depth;
  detail::Runtime& rt = pipeline_->runtime();
  const Scene& sc = pipeline_->scene();
  f.image = tracer_->render(sc.camera, w, h, ro, [&](const std::vector<Vec3>& dirs) {
    return detail::sample_environment(rt, sc.environment.map, dirs);
  });
  f.stats.frame_ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
  f.stats.method = "raytrace";
  f.stats.device = "host (Embree)";
  f.stats.width = w;
  f.stats.height = h;
  f.stats.triangles = pipeline_->scene().triangle_count();
  f.stats.passes = 0;
  return f;
}

Fragments Renderer::fragments(const RenderOptions& options) {
  detail::Pipeline& p = *pipeline_;
  detail::Runtime& rt = p.runtime();
  int w = 0, h = 0;
  resolve_size(p.scene(), options, w, h);
  auto g = p.setup_and_bin(clip_matrix(p.scene(), options, w, h), w, h);
  std::vector<uint32_t> start;
  auto cov = p.count_fragments(g, start);
  p.fill_fragments(g, uint32_t(cov.fragments));
  Fragments out;
  out.stats.stages = rt.take_stage_times();
  out.stats.method = "fragments";
  out.stats.device = rt.info().name;
  out.stats.triangles = p.scene().triangle_count();
  out.stats.passes = 2;
  fill_geometry_stats(out.stats, g);
  out.stats.fragments = cov.fragments;
  out.stats.max_depth_complexity = cov.max_depth_complexity;
  out.stats.mean_depth_complexity = cov.covered_pixels ? double(cov.fragments) / double(cov.covered_pixels) : 0.0;
  out.width = w;
  out.height = h;
  size_t pixels = size_t(w) * h;
  out.count = read_buffer<uint32_t>(rt, "pixel_count", pixels);
  out.offset = read_buffer<uint32_t>(rt, "pixel_offset", pixels);
  out.key = read_buffer<uint64_t>(rt, "frag_key", cov.fragments);
  out.rgba = read_buffer<float>(rt, "frag_color", cov.fragments * 4);
  return out;
}

}  // namespace strata
