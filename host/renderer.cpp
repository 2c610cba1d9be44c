// strata — the public entry points: Context, Renderer and the method registry.
#include "strata/renderer.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>

#include "strata/opencl.hpp"

#include "context_access.hpp"
#include "fragment_lists.hpp"
#include "methods/method.hpp"
#include "pipeline.hpp"
#include "planar_reflection.hpp"
#include "dynamic_cube_map.hpp"
#include "environment_map.hpp"
#include "multisample.hpp"
#include "raytrace.hpp"
#include "scene_edit.hpp"
#include "validate.hpp"

namespace strata {

static_assert(max_image_side == ST_MAX_IMAGE_SIDE, "strata/types.hpp and kernels/shared.h disagree");

Context::Context(const std::string& device_spec, int row_width)
    : runtime_(std::make_unique<detail::Runtime>(device_spec, row_width)) {}
Context::Context(const OpenCLHandles& h)
    : runtime_(std::make_unique<detail::Runtime>(h.context, h.device, h.queue)) {}
Context::~Context() = default;
Context::Context(Context&&) noexcept = default;
Context& Context::operator=(Context&&) noexcept = default;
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

// The per-pixel device buffers a frame may hold at once (image, nearest keys, counts, offsets,
// peeling state, stencil): an upper bound used to refuse sizes the device cannot hold.
constexpr uint64_t kPixelBytesBound = 64;

void resolve_size(const Scene& scene, const RenderOptions& o, const DeviceInfo& device, int& w, int& h) {
  if (o.width < 0 || o.height < 0)
    throw Error("image size " + std::to_string(o.width) + "x" + std::to_string(o.height) + " is negative");
  w = o.width > 0 ? o.width : scene.width;
  h = o.height > 0 ? o.height : scene.height;
  if (w < 1 || h < 1 || w > ST_MAX_IMAGE_SIDE || h > ST_MAX_IMAGE_SIDE)
    throw Error("image size " + std::to_string(w) + "x" + std::to_string(h) + " is outside 1.." +
                std::to_string(ST_MAX_IMAGE_SIDE) + " per side");
  uint64_t pixels = uint64_t(w) * uint64_t(h);
  const uint64_t pixel_bytes = kPixelBytesBound + (o.samples > 1 ? 16 : 0);  // anti-aliasing's sample sum
  auto mib = [](uint64_t b) { return std::to_string(b >> 20) + " MiB"; };
  if (device.global_memory && pixels * pixel_bytes > device.global_memory)
    throw Error("image size " + std::to_string(w) + "x" + std::to_string(h) + " needs up to " +
                    mib(pixels * pixel_bytes) + " of per-pixel buffers; " + device.name + " has " +
                    mib(device.global_memory),
                ErrorKind::OutOfResources);
  if (device.max_allocation && pixels * 16 > device.max_allocation)
    throw Error("image size " + std::to_string(w) + "x" + std::to_string(h) + " needs a " + mib(pixels * 16) +
                    " image buffer; " + device.name + " allocates at most " + mib(device.max_allocation) +
                    " at once",
                ErrorKind::OutOfResources);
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

// A device buffer's first `count` values, copied once from the buffer mapped for reading: a
// vector sized first and then read into would be zeroed first, a second pass over a 12.6 MB
// image for nothing (on a CPU device the map is the buffer's own memory).
template <typename T>
std::vector<T> read_buffer(detail::Runtime& rt, cl::Buffer& b, size_t count, const char* what) {
  if (!count) return {};
  cl_int err = CL_SUCCESS;
  void* mapped = rt.queue().enqueueMapBuffer(b, CL_TRUE, CL_MAP_READ, 0, count * sizeof(T), nullptr, nullptr, &err);
  detail::cl_check(err, (std::string("clEnqueueMapBuffer(") + what + ")").c_str());
  struct Unmap {  // also when the copy throws (std::bad_alloc)
    cl::CommandQueue& q;
    cl::Buffer& b;
    void* p;
    ~Unmap() { q.enqueueUnmapMemObject(b, p); }
  } unmap{rt.queue(), b, mapped};
  const T* src = static_cast<const T*>(mapped);
  return std::vector<T>(src, src + count);
}

}  // namespace

Renderer::Renderer(Context& context, const Scene& scene) {
  // The Pipeline's constructor runs strata::validate on its copy first, before any device work.
  detail::Runtime& rt = detail::runtime_of(context);
  uint64_t before = rt.uploaded_bytes();
  pipeline_ = std::make_unique<detail::Pipeline>(rt, scene);
  methods_ = std::make_unique<detail::MethodSet>();
  pending_upload_bytes_ = rt.uploaded_bytes() - before;
}
Renderer::~Renderer() = default;
Renderer::Renderer(Renderer&&) noexcept = default;
Renderer& Renderer::operator=(Renderer&&) noexcept = default;
double Renderer::upload_ms() const { return pipeline_->device_scene().upload_ms(); }

Frame Renderer::render(const RenderOptions& options) {
  // Every option is checked first, before any device work (a refused frame changes nothing).
  if (options.reflections != ReflectionMode::raster && options.reflections != ReflectionMode::raytrace)
    throw Error("RenderOptions::reflections: no such reflection mode (" + std::to_string(int(options.reflections)) +
                ")");
  int w = 0, h = 0;
  resolve_size(pipeline_->scene(), options, pipeline_->runtime().info(), w, h);
  if (options.reflections == ReflectionMode::raytrace) {
    const int rw = w, rh = h;
    Frame f = raytrace(options, rw, rh);  // checks the ray tracer's options first
    f.stats.scene_upload_bytes = pending_upload_bytes_;
    pending_upload_bytes_ = 0;
    f.stats.key_rank_ms = pipeline_->device_scene().take_rank_ms();
    image_width_ = rw, image_height_ = rh;
    if (!options.read_back) {  // the traced image is made on the host: hand it over in device memory too
      detail::Runtime& rt = pipeline_->runtime();
      size_t bytes = f.image.rgba.size() * sizeof(float);
      detail::Pipeline::Geometry g;
      g.width = rw;
      g.height = rh;
      detail::cl_check(rt.queue().enqueueWriteBuffer(pipeline_->image(g), CL_TRUE, 0, bytes, f.image.rgba.data()),
                       "clEnqueueWriteBuffer(image)");
      f.image.rgba.clear();
    }
    return f;
  }
  detail::check_method_options(options, pipeline_->scene(), options.mirrors && !pipeline_->scene().mirrors.empty());
  const std::string method = to_string(options.method);
  if (options.reflection_depth < 0 || options.reflection_depth > 16)
    throw Error("RenderOptions::reflection_depth must be in 0..16 for the raster, got " +
                std::to_string(options.reflection_depth));
  if (!options.stencil && options.mirrors && !pipeline_->scene().mirrors.empty() && options.method != Method::opaque)
    throw Error("stencil off (the unmasked reflection, one bounce) is shown with the opaque method only; method '" +
                method + "' renders mirrors masked");
  if (options.read_nearest_keys && options.method != Method::opaque && options.method != Method::stipple)
    throw Error("read_nearest_keys: method '" + method + "' keeps no single nearest fragment");
  detail::check_samples(options.samples, "RenderOptions::samples");
  if (options.read_nearest_keys && options.samples > 1)
    throw Error("read_nearest_keys: each of the " + std::to_string(options.samples) +
                " samples has its own nearest keys; render with samples 1 to read them");
  detail::check_environment_request(pipeline_->scene().environment, options.envmap, options.envmap_size);
  if (options.memory_budget && pipeline_->device_scene().texture_bytes() > options.memory_budget)
    throw Error("memory budget of " + std::to_string(options.memory_budget) + " bytes is below the scene's textures (" +
                    std::to_string(pipeline_->device_scene().texture_bytes()) + " bytes with their mip levels)",
                ErrorKind::OutOfResources);
  detail::Runtime& rt = pipeline_->runtime();
  const uint64_t builds_before = rt.program_builds(), uploads_before = rt.uploaded_bytes();
  bool environment_rendered = false;
  detail::Pipeline& p = *pipeline_;
  detail::DeviceScene& ds = p.device_scene();
  detail::RenderingMethod& renderer = methods_->get(options.method);
  p.set_method_reads_planes(renderer.reads_planes());
  const bool bsp_built = renderer.prepare(p);  // one-time work (the BSP tree) outside the frame time
  rt.use_tint(ds.tinted());   // the tint variant only for a scene that has a tinted material
  rt.kernel("raster_layer");  // one-time program build stays out of the frame time
  const Environment& env = p.scene().environment;
  // one-time per method: the scene is static, and the map is rendered with the frame's method
  if (env.present && env.dynamic && (env.map.rgba.empty() || dynamic_map_method_ != method)) {
    const Object& o = p.scene().objects[env.dynamic_object];
    glm::vec3 c = ds.object_centres()[env.dynamic_object];
    Vec3 at = env.box ? detail::environment_box(env, {c.x, c.y, c.z}, p.scene().source).capture
                      : detail::capture_point(env, {c.x, c.y, c.z});
    ds.set_environment_map(EnvironmentMap{});  // the faces see no environment of their own
    ds.use_environment(options.envmap, options.envmap_size, options.envmap_box);
    RenderOptions face = options;
    face.read_nearest_keys = false;
    ds.set_environment_map(detail::render_cube_map(p, glm::vec3(at.x, at.y, at.z), env.dynamic_size, o.first_triangle,
                                                   o.triangle_count, face, renderer));
    dynamic_map_method_ = method;
    environment_rendered = true;
  }
  ds.use_environment(options.envmap, options.envmap_size, options.envmap_box);  // one-time per (kind, size, box)
  rt.take_stage_times();

  Frame f;
  auto t0 = std::chrono::steady_clock::now();
  const glm::mat4 vp = clip_matrix(p.scene(), options, w, h);
  bool mirrors = options.mirrors && !p.scene().mirrors.empty() && options.reflection_depth > 0;
  detail::Pipeline::Geometry g;
  const std::vector<SamplePosition>& positions = sample_positions(options.samples);
  const int samples = int(positions.size());
  f.stats.samples = samples;
  const bool unmasked = mirrors && !options.stencil;  // the unmasked reflection (checked above: opaque)
  auto run_view = [&](const glm::mat4& svp, FrameStats& ss, detail::Pipeline::Geometry& sg) {
    RenderOptions run = options;
    if (unmasked) {
      run.read_nearest_keys = true;  // the mirrors' visible pixels come from the nearest fragments
      sg = p.setup_and_bin(svp, w, h);
      renderer.render(p, sg, run, ss);
      detail::unmasked_reflections(p, svp, w, h, ss);
    } else {
      run.mirrors = mirrors;
      detail::render_frame(p, svp, w, h, run, ss, renderer, sg);
    }
  };
  // Anti-aliasing (multisample.cpp). Multisample shading with a method that takes it (abuffer)
  // and no mirror reflection: one pass, coverage per sample, shaded once per pixel. A mirror's
  // reflection is read per sample (a pixel's covered samples see its reflection there, not the
  // pixel's average), so a frame that renders reflections takes the per-sample path.
  detail::Pipeline::Sampling& sampling = p.sampling();
  struct SamplingReset {
    detail::Pipeline::Sampling& s;
    ~SamplingReset() { s = detail::Pipeline::Sampling{}; }
  } sampling_reset{sampling};
  bool done = false;
  if (samples > 1 && !options.sample_shading && renderer.multisample() && !mirrors) {
    sampling.multisample = positions;
    FrameStats ss;
    detail::Pipeline::Geometry sg;
    run_view(vp, ss, sg);
    done = !sampling.fallback;
    sampling = detail::Pipeline::Sampling{};
    if (done) {
      f.stats = ss;
      f.stats.samples = samples;
      f.stats.multisample_pass = true;
      g = sg;
    } else {
      f.stats.multisample_fallback = true;
    }
  }
  // Otherwise the whole frame (mirrors' views included) once per sample position, through the
  // sample's offset view-projection, shaded there (sample shading) or at the pixel's centre,
  // summed in sample order and averaged.
  double covered = 0;
  for (int k = 0; !done && k < samples; ++k) {
    const glm::mat4 svp = samples == 1 ? vp : detail::sample_view_projection(vp, w, h, positions[size_t(k)]);
    const bool at_centre = samples > 1 && !options.sample_shading;
    sampling.shade_dx = at_centre ? -float(positions[size_t(k)].x) / 16.0f : 0.0f;
    sampling.shade_dy = at_centre ? -float(positions[size_t(k)].y) / 16.0f : 0.0f;
    FrameStats ss;
    detail::Pipeline::Geometry sg;
    run_view(svp, ss, sg);
    if (samples > 1) detail::accumulate_sample(p, sg, k, samples);
    const bool fell_back = f.stats.multisample_fallback;
    detail::merge_sample(f.stats, g, covered, ss, sg, k == 0);
    f.stats.multisample_fallback = fell_back;
  }
  f.stats.stages = rt.take_stage_times();  // waits: the image is finished in device memory
  f.stats.frame_ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();

  f.stats.method = method;
  f.stats.device = rt.info().name;
  f.stats.triangles = p.scene().triangle_count();
  fill_geometry_stats(f.stats, g);
  f.stats.device_bytes = rt.peak_device_bytes() + ds.scene_bytes();
  f.stats.texture_bytes = ds.texture_bytes();
  f.stats.program_builds = uint32_t(rt.program_builds() - builds_before);
  f.stats.scene_upload_bytes = pending_upload_bytes_ + (rt.uploaded_bytes() - uploads_before);
  pending_upload_bytes_ = 0;
  f.stats.key_rank_ms = ds.take_rank_ms();
  f.stats.bsp_built = bsp_built;
  f.stats.environment_rendered = environment_rendered;
  f.image.width = image_width_ = w;
  f.image.height = image_height_ = h;
  auto t1 = std::chrono::steady_clock::now();
  if (options.read_back) f.image.rgba = read_buffer<float>(rt, p.image(), size_t(w) * h * 4, "image");
  if (options.read_nearest_keys) {
    f.nearest_key = read_buffer<uint64_t>(rt, p.nearest_keys(), size_t(w) * h, "nearest keys");
    f.primitive_of_key = ds.primitive_of_key();
  }
  f.stats.readback_ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t1).count();
  return f;
}

void Renderer::set_camera(const Camera& camera) {
  detail::check_camera(camera, "set_camera: camera");  // as validate() checks a scene's camera
  pipeline_->device_scene().set_camera(camera);
}

const Scene& Renderer::scene() const { return pipeline_->scene(); }

void Renderer::scene_changed(bool geometry) {
  if (geometry) methods_->geometry_changed();  // the BSP tree's planes are the triangles'
  tracer_.reset();             // the BVH and the traced materials and lights
  const Environment& env = pipeline_->scene().environment;
  if (env.present && env.dynamic) pipeline_->device_scene().set_environment_map(EnvironmentMap{});  // rendered again
  dynamic_map_method_.clear();
}

void Renderer::set_object_transform(uint32_t object, const std::array<float, 16>& m) {
  const Scene& sc = pipeline_->scene();
  if (original_positions_.empty()) original_positions_ = sc.positions, original_normals_ = sc.normals;
  if (original_mirrors_.empty()) original_mirrors_ = sc.mirrors;
  // Every check first (scene_edit.cpp): a refused matrix changes nothing.
  detail::PlacedObject placed =
      detail::place_object(sc, original_positions_, original_normals_, original_mirrors_, object, m);
  uint64_t before = pipeline_->runtime().uploaded_bytes();
  pipeline_->device_scene().update_object(object, placed.positions, placed.normals);
  for (const auto& [i, mi] : placed.mirrors) pipeline_->device_scene().set_mirror(i, mi);
  pending_upload_bytes_ += pipeline_->runtime().uploaded_bytes() - before;
  scene_changed(true);
}

void Renderer::set_material(uint32_t index, const Material& material) {
  const Scene& sc = pipeline_->scene();
  if (index >= sc.materials.size())
    throw Error("set_material: index is " + std::to_string(index) + ", but the scene has " +
                std::to_string(sc.materials.size()) + " materials");
  detail::check_material(material, "set_material: materials[" + std::to_string(index) + "]");
  detail::check_material_texture(material, sc, "set_material: materials[" + std::to_string(index) + "]");
  uint64_t before = pipeline_->runtime().uploaded_bytes();
  pipeline_->device_scene().update_material(index, material);
  pending_upload_bytes_ += pipeline_->runtime().uploaded_bytes() - before;
  scene_changed(false);
}

void Renderer::set_light(uint32_t index, const Light& light) {
  const Scene& sc = pipeline_->scene();
  if (index >= sc.lights.size())
    throw Error("set_light: index is " + std::to_string(index) + ", but the scene has " +
                std::to_string(sc.lights.size()) + " lights");
  detail::check_light(light, "set_light: lights[" + std::to_string(index) + "]");
  uint64_t before = pipeline_->runtime().uploaded_bytes();
  pipeline_->device_scene().update_light(index, light);
  pending_upload_bytes_ += pipeline_->runtime().uploaded_bytes() - before;
  scene_changed(false);
}

DeviceImage Renderer::device_image() const {
  if (!image_width_) throw Error("device_image: no frame rendered yet");
  DeviceImage d;
  d.buffer = pipeline_->image()();
  d.width = image_width_;
  d.height = image_height_;
  d.row_pitch = size_t(image_width_) * 16;
  return d;
}

Frame Renderer::raytrace(const RenderOptions& options, int w, int h) {
  detail::check_samples(options.samples, "RenderOptions::samples");
  if (options.use_view_projection)
    throw Error("reflections raytrace: renders the scene camera, not RenderOptions::view_projection");
  if (options.reflection_depth < 0 || options.reflection_depth > 64)
    throw Error("RenderOptions::reflection_depth must be in 0..64 for the ray tracer, got " +
                std::to_string(options.reflection_depth));
  if (!(options.tolerance >= 0.0f && options.tolerance < 1.0f))
    throw Error("RenderOptions::tolerance must be in [0, 1), got " + std::to_string(options.tolerance));
  if (!tracer_) {  // one-time: the BVH and the environment's upload; a dynamic environment is the
                   // scene itself, traced exactly
    Scene traced = pipeline_->scene();
    if (traced.environment.dynamic) traced.environment = Environment{};
    detail::RayTracer::EnvironmentSampler sampler;
    if (traced.environment.present) {
      auto device_env = std::make_shared<detail::DeviceEnvironment>(pipeline_->runtime(), traced.environment.map);
      sampler = [device_env](const std::vector<Vec3>& dirs) { return device_env->sample(dirs); };
    }
    tracer_ = std::make_unique<detail::RayTracer>(traced, std::move(sampler));
  }
  Frame f;
  auto t0 = std::chrono::steady_clock::now();
  detail::RaytraceOptions ro;
  ro.max_depth = options.reflection_depth;
  ro.tolerance = options.tolerance;
  if (options.raytrace_samples < 1 || options.raytrace_samples > 1 << 20)
    throw Error("RenderOptions::raytrace_samples must be in [1, 1048576], got " +
                std::to_string(options.raytrace_samples));
  ro.glossy_samples = options.raytrace_samples;
  ro.seed = options.raytrace_seed;
  // anti-aliasing: one ray per sample position, averaged in sample order as the raster resolves
  const std::vector<SamplePosition>& positions = sample_positions(options.samples);
  std::vector<float> sum;
  for (size_t k = 0; k < positions.size(); ++k) {
    ro.sample_x = double(positions[k].x) / 16.0;
    ro.sample_y = double(positions[k].y) / 16.0;
    f.image = tracer_->render(pipeline_->scene().camera, w, h, ro);
    if (positions.size() == 1) break;
    if (k == 0) {
      sum = f.image.rgba;
    } else if (k + 1 < positions.size()) {
      for (size_t i = 0; i < sum.size(); ++i) sum[i] += f.image.rgba[i];
    } else {
      const float scale = 1.0f / float(positions.size());
      for (size_t i = 0; i < sum.size(); ++i) f.image.rgba[i] = (sum[i] + f.image.rgba[i]) * scale;
    }
  }
  f.stats.samples = int(positions.size());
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
  detail::check_samples(options.samples, "RenderOptions::samples");
  const bool one_sample = options.samples > 1 && !options.sample_shading;
  if (options.samples > 1 && options.sample_shading)
    throw Error("fragments: one sample position at a time under sample shading; give a sample's matrix "
                "(sample_view_projection) as RenderOptions::view_projection with samples 1");
  if (one_sample && (options.sample < 0 || options.sample >= options.samples))
    throw Error("fragments: a multisample frame's fragments are listed one sample at a time: "
                "RenderOptions::sample must be in 0.." + std::to_string(options.samples - 1) + ", got " +
                std::to_string(options.sample));
  detail::Pipeline& p = *pipeline_;
  detail::Runtime& rt = p.runtime();
  detail::Pipeline::Sampling& sampling = p.sampling();
  struct SamplingReset {
    detail::Pipeline::Sampling& s;
    ~SamplingReset() { s = detail::Pipeline::Sampling{}; }
  } sampling_reset{sampling};
  if (one_sample) {  // unshifted geometry, the sample's coverage and depth, shaded at the centre
    const SamplePosition& sp = sample_positions(options.samples)[size_t(options.sample)];
    sampling.fragment_sample = true;
    sampling.sample_x = sp.x;
    sampling.sample_y = sp.y;
  }
  int w = 0, h = 0;
  resolve_size(p.scene(), options, rt.info(), w, h);
  p.set_method_reads_planes(false);  // the lists' shading alone reads them
  auto g = p.setup_and_bin(clip_matrix(p.scene(), options, w, h), w, h);
  std::vector<uint32_t> start;
  detail::FragmentLists& lists = p.fragment_lists();
  auto cov = lists.count(g, start);
  lists.fill(g, uint32_t(cov.fragments));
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
  out.count = read_buffer<uint32_t>(rt, lists.pixel_counts(), pixels, "fragments per pixel");
  out.offset = read_buffer<uint32_t>(rt, lists.pixel_offsets(), pixels, "fragment offsets");
  out.key = read_buffer<uint64_t>(rt, lists.keys(), cov.fragments, "fragment keys");
  if (rt.tint()) {  // colour, then transmittance (kernels/common.cl)
    std::vector<float> both = read_buffer<float>(rt, lists.colors(), cov.fragments * 8, "fragment colours");
    out.rgba.resize(cov.fragments * 4);
    out.transmittance.resize(cov.fragments * 3);
    for (size_t i = 0; i < cov.fragments; ++i) {
      std::copy_n(&both[8 * i], 4, &out.rgba[4 * i]);
      std::copy_n(&both[8 * i + 4], 3, &out.transmittance[3 * i]);
    }
  } else {
    out.rgba = read_buffer<float>(rt, lists.colors(), cov.fragments * 4, "fragment colours");
  }
  out.primitive_of_key = p.device_scene().primitive_of_key();
  return out;
}

}  // namespace strata
