#include "pipeline.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstring>
#include <glm/gtc/matrix_transform.hpp>

#include "environment_map.hpp"
#include "validate.hpp"

namespace strata::detail {

static_assert(sizeof(StSetupTri) == 128, "StSetupTri must match its OpenCL C layout");
static_assert(sizeof(StMaterial) == 48, "StMaterial must match its OpenCL C layout");
static_assert(sizeof(StLight) == 32, "StLight must match its OpenCL C layout");
static_assert(sizeof(StBspDecision) == 32, "StBspDecision must match its OpenCL C layout");

namespace {

constexpr size_t kLocal1D = 64;  // elementwise kernels
constexpr size_t kLocalTile = 1; // one work-item per tile or per chunk: one group each
constexpr uint32_t kSmallScan = 1u << 15; // below this, one sequential work-item beats 3 launches

StLight device_light(const Light& l) {
  const Vec3& v = l.type == LightType::Point ? l.position : l.direction;
  return {v.x, v.y, v.z, l.color.x, l.color.y, l.color.z,
          l.type == LightType::Point ? ST_LIGHT_POINT : ST_LIGHT_DIRECTIONAL, 0};
}

glm::vec3 centre_of(const Scene& sc, const Object& o) {
  Vec3 c = object_centre(sc, o);
  return {c.x, c.y, c.z};
}

template <typename T>
T read_one(Runtime& rt, cl::Buffer& b, size_t index) {
  T v{};
  cl_check(rt.queue().enqueueReadBuffer(b, CL_TRUE, index * sizeof(T), sizeof(T), &v), "clEnqueueReadBuffer");
  return v;
}

glm::dvec3 d3(const Vec3& v) { return {v.x, v.y, v.z}; }

}  // namespace

StMaterial device_material(const Material& m) {
  return {m.color.x, m.color.y, m.color.z, m.alpha, m.ambient, m.diffuse, m.specular, m.shininess,
          m.reflectivity, m.model == ShadingModel::Phong ? ST_MODEL_PHONG : ST_MODEL_UNLIT, 0, 0};
}

glm::mat4 view_projection(const Camera& camera, int width, int height) {
  glm::dmat4 view = glm::lookAt(d3(camera.eye), d3(camera.target), d3(camera.up));
  glm::dmat4 proj = glm::perspective(glm::radians(double(camera.fov_y_deg)), double(width) / double(height),
                                     double(camera.near), double(camera.far));
  return glm::mat4(proj * view);
}

Pipeline::Pipeline(Runtime& rt, Scene scene) : rt_(rt), scene_(std::move(scene)) {
  const Scene& sc = scene_;
  auto t0 = std::chrono::steady_clock::now();
  triangles_ = sc.triangle_count();
  validate(sc);  // the loader's validation (scene.hpp), before any device work
  static_assert(sizeof(Vec3) == 12);
  positions_ = upload_static(sc.positions, "positions");
  normals_ = upload_static(sc.normals, "normals");
  tri_material_ = upload_static(sc.triangle_material, "triangle materials");
  std::vector<StMaterial> mats;
  for (const Material& m : sc.materials) mats.push_back(device_material(m));
  materials_ = upload_static(mats, "materials");
  std::vector<StLight> lights;
  for (const Light& l : sc.lights) lights.push_back(device_light(l));
  light_count_ = uint32_t(lights.size());
  lights_ = upload_static(lights, "lights");
  rank_triangles();
  use_environment(EnvmapKind::as_loaded);
  for (const Object& o : sc.objects) object_centres_.push_back(centre_of(sc, o));
  tri_mirror_.assign(triangles_, ST_NONE);
  for (size_t m = 0; m < sc.mirrors.size(); ++m) {
    const Object& o = sc.objects.at(sc.mirrors[m].object);
    for (uint32_t t = o.first_triangle; t < o.first_triangle + o.triangle_count && t < triangles_; ++t)
      tri_mirror_[t] = uint32_t(m);
  }
  tri_mirror_buf_ = upload_static(tri_mirror_, "triangle mirrors");
  no_mirror_weight_ = upload_static(std::vector<float>(std::max<size_t>(sc.mirrors.size(), 1), 0.0f),
                                    "no mirror reflections");
  no_mirror_images_ = upload_static(std::vector<float>(4, 0.0f), "no mirror images");
  cl_check(rt.queue().finish(), "clFinish");
  upload_ms_ = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
}

void Pipeline::update_object(uint32_t object, const std::vector<Vec3>& positions, const std::vector<Vec3>& normals) {
  const Object& o = scene_.objects.at(object);
  size_t first = 3 * size_t(o.first_triangle), n = 3 * size_t(o.triangle_count);
  if (positions.size() != n || normals.size() != n)
    throw Error("internal: update_object needs 3 positions and normals per triangle", ErrorKind::Internal);
  std::copy(positions.begin(), positions.end(), scene_.positions.begin() + std::ptrdiff_t(first));
  std::copy(normals.begin(), normals.end(), scene_.normals.begin() + std::ptrdiff_t(first));
  rt_.write(positions_, first * sizeof(Vec3), n * sizeof(Vec3), positions.data(), "positions");
  rt_.write(normals_, first * sizeof(Vec3), n * sizeof(Vec3), normals.data(), "normals");
  object_centres_[object] = centre_of(scene_, o);
  rank_triangles();  // the key ids follow the positions and normals
}

void Pipeline::update_material(uint32_t index, const Material& m) {
  scene_.materials.at(index) = m;
  StMaterial d = device_material(m);
  rt_.write(materials_, index * sizeof(StMaterial), sizeof d, &d, "materials");
  rank_triangles();  // and the materials' parameters
}

void Pipeline::rank_triangles() {
  auto t0 = std::chrono::steady_clock::now();
  std::vector<uint32_t> ids = strata::key_ids(scene_);
  std::vector<uint32_t> prims(ids.size());
  for (uint32_t t = 0; t < ids.size(); ++t) prims[ids[t]] = t;
  rank_ms_ = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
  pending_rank_ms_ += rank_ms_;
  if (!key_ids_buf_()) {  // the first upload
    key_ids_buf_ = upload_static(ids, "key ids");
    primitive_of_key_buf_ = upload_static(prims, "primitives by key id");
  } else {
    // an edit: rewrite only the span of ids that changed (none when the order stayed)
    auto rewrite = [&](cl::Buffer& b, const std::vector<uint32_t>& old, const std::vector<uint32_t>& now,
                       const char* what) {
      auto first = std::mismatch(old.begin(), old.end(), now.begin()).first;
      if (first == old.end()) return;
      auto last = std::mismatch(old.rbegin(), old.rend(), now.rbegin()).first.base();
      size_t i = size_t(first - old.begin()), count = size_t(last - first);
      rt_.write(b, i * sizeof(uint32_t), count * sizeof(uint32_t), now.data() + i, what);
    };
    rewrite(key_ids_buf_, key_ids_, ids, "key ids");
    rewrite(primitive_of_key_buf_, primitive_of_key_, prims, "primitives by key id");
  }
  key_ids_ = std::move(ids);
  primitive_of_key_ = std::move(prims);
}

void Pipeline::update_light(uint32_t index, const Light& l) {
  scene_.lights.at(index) = l;
  StLight d = device_light(l);
  rt_.write(lights_, index * sizeof(StLight), sizeof d, &d, "lights");
}

void Pipeline::use_environment(EnvmapKind kind, int size, bool box) {
  const Environment& env = scene_.environment;
  check_environment_request(env, kind, size);
  if (!env.present || env.map.rgba.empty()) {  // none, or a dynamic map not rendered yet
    if (env_kind_ == ST_ENV_NONE && env_uploaded_) return;
    env_ = upload_static(std::vector<float>(4, 0.0f), "no environment");
    env_kind_ = ST_ENV_NONE;
    env_request_.clear();
    env_uploaded_ = true;
    return;
  }
  EnvironmentMap::Kind want = env.map.kind;
  if (kind == EnvmapKind::latlong) want = EnvironmentMap::LatLong;
  else if (kind == EnvmapKind::cube) want = EnvironmentMap::Cube;
  else if (kind == EnvmapKind::sphere) want = EnvironmentMap::Sphere;
  bool boxed = box && env.box;
  std::string request = std::to_string(int(want)) + "/" + std::to_string(size) + "/" + (boxed ? "box" : "distant");
  if (env_uploaded_ && env_request_ == request) return;
  const EnvironmentMap& src = env.map;
  int w = src.width, h = src.height;
  if (size > 0) {  // the map's width: a cube's face, a lat-long's width (height half of it), a sphere map's side
    w = size;
    h = want == EnvironmentMap::LatLong ? std::max(size / 2, 1) : size;
  } else if (want != src.kind) {
    // the same detail at each parameterization: a cube face a quarter of a lat-long's width, a
    // sphere map as tall as the lat-long, and back
    int base = src.kind == EnvironmentMap::LatLong ? src.width / 4 : src.kind == EnvironmentMap::Cube ? src.width : src.width / 2;
    if (want == EnvironmentMap::Cube) w = h = std::max(base, 4);
    else if (want == EnvironmentMap::Sphere) w = h = std::max(2 * base, 8);
    else w = std::max(4 * base, 8), h = w / 2;
  }
  bool as_loaded = want == src.kind && w == src.width && h == src.height;
  EnvironmentMap m = as_loaded ? src : convert_environment(rt_, src, want, w, h);
  std::vector<float> texels = device_texels(m);
  if (boxed) {
    glm::vec3 c = env.dynamic ? object_centres_.at(env.dynamic_object) : glm::vec3(0.0f);
    std::vector<float> rec = box_record(environment_box(env, {c.x, c.y, c.z}, scene_.source));
    texels.insert(texels.end(), rec.begin(), rec.end());
  }
  env_ = upload_static(texels, "environment map");
  env_kind_ = uint32_t(m.kind) | (boxed ? ST_ENV_BOX : 0u);
  env_width_ = m.width;
  env_height_ = m.height;
  env_request_ = request;
  env_uploaded_ = true;
}

void check_environment_request(const Environment& env, EnvmapKind kind, int size) {
  if (size < 0 || size > kMaxEnvironmentSide)
    throw Error("RenderOptions::envmap_size is " + std::to_string(size) + ": expected 0 (the default size) or 1.." +
                std::to_string(kMaxEnvironmentSide));
  if (kind != EnvmapKind::as_loaded && kind != EnvmapKind::latlong && kind != EnvmapKind::cube &&
      kind != EnvmapKind::sphere)
    throw Error("RenderOptions::envmap: no such environment map kind (" + std::to_string(int(kind)) + ")");
  if (kind != EnvmapKind::as_loaded && !env.present)
    throw Error("envmap " + to_string(kind) + ": the scene has no environment");
}

uint64_t Pipeline::scan(const std::string& stage, cl::Buffer& in, uint32_t n, cl::Buffer& out, bool read_total) {
  if (n == 0) {
    static const uint32_t zero = 0;
    cl_check(rt_.queue().enqueueWriteBuffer(out, CL_TRUE, 0, sizeof zero, &zero), "clEnqueueWriteBuffer(scan)");
    return 0;
  }
  if (n <= kSmallScan) {
    cl::Kernel k = rt_.kernel("scan_small");
    set_args(k, in, n, out);
    rt_.launch(stage, k, 1, kLocalTile);
    return read_total ? read_one<uint32_t>(rt_, out, n) : 0;
  }
  // ~4096 blocks at most: the middle pass is one sequential work-item over the block sums.
  uint32_t block = std::max<uint32_t>(256, (n + 4095) / 4096);
  uint32_t nblocks = (n + block - 1) / block;
  cl::Buffer& sums = rt_.buffer(stage + ".sums", (size_t(nblocks) + 1) * sizeof(uint32_t));
  cl::Kernel a = rt_.kernel("scan_block_sums"), b = rt_.kernel("scan_sums"), c = rt_.kernel("scan_apply");
  set_args(a, in, n, block, sums);
  rt_.launch(stage, a, nblocks, kLocal1D);
  set_args(b, sums, nblocks);
  rt_.launch(stage, b, 1, kLocalTile);
  set_args(c, in, n, block, sums, out);
  rt_.launch(stage, c, nblocks, kLocal1D);
  return read_total ? read_one<uint32_t>(rt_, out, n) : 0;
}

Pipeline::Geometry Pipeline::setup_and_bin(const glm::mat4& m, int width, int height, const StSetupParams& sp) {
  Geometry g;
  g.width = width;
  g.height = height;
  g.tiles_x = uint32_t(width + ST_TILE - 1) / ST_TILE;
  g.tiles_y = uint32_t(height + ST_TILE - 1) / ST_TILE;
  g.tiles = g.tiles_x * g.tiles_y;

  cl::Buffer& mvp = rt_.buffer("mvp", sizeof(float) * 16);
  frame_mvp_ = m;  // deferred copies read host memory later: keep it alive in the pipeline
  cl_check(rt_.queue().enqueueWriteBuffer(mvp, CL_FALSE, 0, sizeof(float) * 16, &frame_mvp_[0][0]),
           "clEnqueueWriteBuffer(mvp)");
  cl::Buffer& stats = rt_.buffer("setup.stats", sizeof(uint32_t) * ST_STAT_COUNT);
  static const uint32_t zeros[ST_STAT_COUNT] = {};
  cl_check(rt_.queue().enqueueWriteBuffer(stats, CL_FALSE, 0, sizeof zeros, zeros), "clEnqueueWriteBuffer(stats)");

  // Setup: count, scan, emit — the output is exactly the accepted triangles, in key-id order
  // (counts and offsets are indexed by key id), so every tile's bin is in key-id order.
  cl::Buffer& counts = rt_.buffer("setup.counts", size_t(triangles_) * sizeof(uint32_t));
  cl::Buffer& offsets = rt_.buffer("setup.offsets", (size_t(triangles_) + 1) * sizeof(uint32_t));
  cl::Kernel k = rt_.kernel("setup_count");
  set_args(k, positions_, triangles_, mvp, width, height, sp, key_ids_buf_, counts, stats,
           rt_.buffer("setup.key_flags", size_t(triangles_) * sizeof(uint32_t)));
  rt_.launch("setup.count", k, triangles_, kLocal1D);
  uint64_t total = scan("setup.scan", counts, triangles_, offsets);
  g.setup_triangles = uint32_t(total);
  cl::Buffer& tris = rt_.buffer("setup.triangles", size_t(total) * sizeof(StSetupTri));
  cl::Buffer& work = rt_.buffer("bin.work", std::max<size_t>(total, 1) * sizeof(uint32_t));
  k = rt_.kernel("setup_emit");
  const cl_uint work_cap = cl_uint(std::max<uint64_t>(1, 0xffffffffull / std::max<uint64_t>(total, 1)));
  set_args(k, positions_, triangles_, mvp, width, height, sp, primitive_of_key_buf_, offsets, tris, work, work_cap);
  rt_.launch("setup.emit", k, triangles_, kLocal1D);
  cl_check(rt_.queue().enqueueReadBuffer(stats, CL_FALSE, 0, sizeof frame_counters_, frame_counters_),
           "clEnqueueReadBuffer(setup counters)");

  // Binning: contiguous chunks of triangles, one work-item each, so tile lists keep setup
  // (key-id) order with no atomics. 16 chunks (fewer only for fewer triangles) of about equal
  // work, the tiles their bounding boxes span: a few large triangles can touch thousands of
  // tiles, so even small scenes are spread over the threads, while the chunks × tiles counter
  // matrix stays small.
  uint32_t chunks = std::clamp<uint32_t>(g.setup_triangles, 1, 16);
  cl::Buffer& work_start = rt_.buffer("bin.work_start", (size_t(g.setup_triangles) + 1) * sizeof(uint32_t));
  scan("bin.work", work, g.setup_triangles, work_start, false);
  cl::Buffer& bounds = rt_.buffer("bin.bounds", (size_t(chunks) + 1) * sizeof(uint32_t));
  k = rt_.kernel("bin_bounds");
  set_args(k, work_start, g.setup_triangles, chunks, bounds);
  rt_.launch("bin.bounds", k, chunks + 1, kLocalTile);
  size_t cells = size_t(chunks) * g.tiles;
  cl::Buffer& bin_counts = rt_.buffer("bin.counts", cells * sizeof(uint32_t));
  cl::Buffer& totals = rt_.buffer("bin.totals", size_t(g.tiles) * sizeof(uint32_t));
  cl::Buffer& tile_start = rt_.buffer("bin.tile_start", (size_t(g.tiles) + 1) * sizeof(uint32_t));
  const cl::Buffer& tile_mask = view_.tile_mask ? *view_.tile_mask : no_mirror_images_;
  const cl_uint use_mask = view_.tile_mask ? 1 : 0;
  k = rt_.kernel("bin_count");
  set_args(k, tris, bounds, g.tiles_x, g.tiles, tile_mask, use_mask, bin_counts);
  rt_.launch("bin.count", k, chunks, kLocalTile);  // also zeroes each chunk's counters
  k = rt_.kernel("bin_offsets");
  set_args(k, bin_counts, chunks, g.tiles, totals);
  rt_.launch("bin.offsets", k, g.tiles, kLocal1D);
  g.bin_entries = scan("bin.scan", totals, g.tiles, tile_start);
  cl::Buffer& bins = rt_.buffer("bin.entries", size_t(g.bin_entries) * sizeof(uint32_t));
  k = rt_.kernel("bin_fill");
  set_args(k, tris, bounds, g.tiles_x, g.tiles, tile_mask, use_mask, bin_counts, tile_start, bins);
  rt_.launch("bin.fill", k, g.setup_triangles ? chunks : 0, kLocalTile);
  std::memcpy(g.counters, frame_counters_, sizeof g.counters);  // complete: the bin scan's read waited
  return g;
}

cl_uint Pipeline::set_tile_args(cl::Kernel& k, const Geometry& g) {
  set_args(k, rt_.buffer("setup.triangles", 0), rt_.buffer("bin.entries", 0), rt_.buffer("bin.tile_start", 0),
           g.tiles_x, g.width, g.height);
  set_shade_args(k, 6, g);
  return kTileArgCount;
}

glm::vec3 Pipeline::view_eye() const {
  const Vec3& c = scene_.camera.eye;
  return view_.has_eye ? view_.eye : glm::vec3(c.x, c.y, c.z);
}

void Pipeline::set_shade_args(cl::Kernel& k, cl_uint first, const Geometry& g) {
  glm::vec3 e = view_eye();
  StShadeParams params{e.x,         e.y,         e.z,      light_count_, env_kind_, env_width_, env_height_,
                       scene_.environment.intensity, g.width, g.height};
  cl_uint i = first;
  const cl::Buffer* weight = view_.mirror_weight ? view_.mirror_weight : &no_mirror_weight_;
  const cl::Buffer* images = view_.mirror_images ? view_.mirror_images : &no_mirror_images_;
  for (const cl::Buffer* b : std::initializer_list<const cl::Buffer*>{&positions_, &normals_, &tri_material_, &materials_, &lights_, &env_, &tri_mirror_buf_,
                              weight, images})
    cl_check(k.setArg(i++, *b), "clSetKernelArg(shade inputs)");
  cl_check(k.setArg(i++, params), "clSetKernelArg(shade params)");
  if (i != first + 10) throw Error("internal: SHADE_INPUT_ARGS has 10 arguments", ErrorKind::Internal);
}

Pipeline::LayerResult Pipeline::tile_results(uint32_t tiles) {
  std::vector<uint32_t> s(size_t(tiles) * ST_TILE_STATS);
  cl_check(rt_.queue().enqueueReadBuffer(rt_.buffer("raster.tile_stats", s.size() * 4), CL_TRUE, 0, s.size() * 4,
                                         s.data()),
           "clEnqueueReadBuffer(tile stats)");
  LayerResult r;
  for (uint32_t t = 0; t < tiles; ++t) {
    const uint32_t* ts = &s[size_t(t) * ST_TILE_STATS];
    r.coverage.fragments += ts[ST_TS_FRAGMENTS];
    r.coverage.max_depth_complexity = std::max(r.coverage.max_depth_complexity, ts[ST_TS_MAX_COUNT]);
    r.coverage.covered_pixels += ts[ST_TS_COVERED];
    r.won += ts[ST_TS_WON];
    if (ts[ST_TS_WON]) r.flagged_fragments += ts[ST_TS_FRAGMENTS];
    float t_max;
    std::memcpy(&t_max, &ts[ST_TS_MAX_T], 4);
    r.max_transmittance = std::max(r.max_transmittance, t_max);
  }
  return r;
}

cl_float4 Pipeline::background() const {
  if (view_.transparent_background) return {{0.0f, 0.0f, 0.0f, 0.0f}};
  const Vec4& bg = scene_.background;
  return {{bg.x * bg.w, bg.y * bg.w, bg.z * bg.w, bg.w}};
}

Pipeline::LayerResult Pipeline::raster_layer(const Geometry& g, const StLayerParams& params, const std::string& stage,
                                             const std::string& out, const std::string& keys,
                                             const std::string& stencil) {
  size_t pixels = size_t(g.width) * size_t(g.height);
  bool peeling = params.peel != ST_PEEL_NONE, under = params.resolve == ST_RESOLVE_UNDER;
  StLayerParams lp = params;
  cl_float4 bg = background();
  lp.bg_r = bg.s[0];
  lp.bg_g = bg.s[1];
  lp.bg_b = bg.s[2];
  lp.bg_a = bg.s[3];
  cl::Kernel k = rt_.kernel("raster_layer");
  cl_uint i = set_tile_args(k, g);
  cl_check(k.setArg(i++, lp), "clSetKernelArg(layer params)");
  for (auto [name, bytes] : {std::pair{out.c_str(), pixels * sizeof(cl_float4)},
                             std::pair{"peel.transmittance", under ? pixels * sizeof(float) : 0},
                             std::pair{"peel.layer_z", peeling ? pixels * sizeof(float) : 0},
                             std::pair{"peel.layer_id", peeling ? pixels * sizeof(uint32_t) : 0},
                             std::pair{keys.c_str(), lp.write_keys ? pixels * sizeof(uint64_t) : 0},
                             std::pair{stencil.c_str(), lp.use_stencil ? pixels : 0},
                             std::pair{"raster.tile_stats", size_t(g.tiles) * ST_TILE_STATS * sizeof(uint32_t)}})
    cl_check(k.setArg(i++, rt_.buffer(name, bytes)), "clSetKernelArg(raster_layer buffers)");
  rt_.launch(stage, k, g.tiles, kLocalTile);
  return tile_results(g.tiles);
}

void Pipeline::peel_init(const Geometry& g) {
  cl_uint pixels = cl_uint(size_t(g.width) * size_t(g.height));
  cl::Kernel k = rt_.kernel("peel_init");
  set_args(k, pixels, rt_.buffer("image", pixels * sizeof(cl_float4)),
           rt_.buffer("peel.transmittance", pixels * sizeof(float)), rt_.buffer("peel.layer_z", pixels * sizeof(float)),
           rt_.buffer("peel.layer_id", pixels * sizeof(uint32_t)));
  rt_.launch("peel.init", k, pixels, kLocal1D);
}

void Pipeline::finish_under(const Geometry& g) {
  cl_uint pixels = cl_uint(size_t(g.width) * size_t(g.height));
  cl::Kernel k = rt_.kernel("finish_under");
  set_args(k, pixels, rt_.buffer("image", 0), rt_.buffer("peel.transmittance", 0), background());
  rt_.launch("peel.finish", k, pixels, kLocal1D);
}

Pipeline::Coverage Pipeline::count_fragments(const Geometry& g, std::vector<uint32_t>& tile_frag_start,
                                             bool only_flagged) {
  size_t pixels = size_t(g.width) * size_t(g.height);
  cl::Buffer& pixel_count = rt_.buffer("pixel_count", pixels * sizeof(uint32_t));
  cl::Buffer& tile_count = rt_.buffer("frag.tile_count", size_t(g.tiles) * sizeof(uint32_t));
  cl::Buffer& start = rt_.buffer("frag.tile_start", (size_t(g.tiles) + 1) * sizeof(uint32_t));
  cl::Buffer& tile_stats = rt_.buffer("raster.tile_stats", size_t(g.tiles) * ST_TILE_STATS * sizeof(uint32_t));
  cl::Kernel k = rt_.kernel("raster_count");
  set_args(k, rt_.buffer("setup.triangles", 0), rt_.buffer("bin.entries", 0), rt_.buffer("bin.tile_start", 0),
           g.tiles_x, g.width, g.height, pixel_count, tile_count, tile_stats, cl_uint(only_flagged));
  rt_.launch("raster.count", k, g.tiles, kLocalTile);
  uint64_t fragments = scan("frag.scan", tile_count, g.tiles, start);
  tile_frag_start.resize(size_t(g.tiles) + 1);
  cl_check(rt_.queue().enqueueReadBuffer(start, CL_TRUE, 0, tile_frag_start.size() * 4, tile_frag_start.data()),
           "clEnqueueReadBuffer(fragment tile starts)");
  LayerResult r = tile_results(g.tiles);
  // per-tile sums are exact; the device scan is 32-bit
  const uint64_t listed = only_flagged ? r.flagged_fragments : r.coverage.fragments;
  if (listed != fragments)
    throw Error(std::string(only_flagged ? "the tiles of more than 256 triangles have " : "frame has ") +
                std::to_string(listed) + " fragments, more than the fragment buffer's 2^32 limit");
  return r.coverage;
}

void Pipeline::fill_fragments(const Geometry& g, uint32_t frag_count) {
  size_t pixels = size_t(g.width) * size_t(g.height);
  cl::Kernel k = rt_.kernel("raster_fill");
  cl_uint i = set_tile_args(k, g);
  for (cl::Buffer* b : {&rt_.buffer("pixel_count", 0), &rt_.buffer("frag.tile_start", 0),
                        &rt_.buffer("pixel_offset", pixels * sizeof(uint32_t)),
                        &rt_.buffer("frag_key", size_t(frag_count) * sizeof(uint64_t)),
                        &rt_.buffer("frag_color", size_t(frag_count) * sizeof(cl_float4))})
    cl_check(k.setArg(i++, *b), "clSetKernelArg(raster_fill)");
  rt_.launch("raster.fill", k, g.tiles, kLocalTile);
}

void Pipeline::fill_and_composite(const Geometry& g, uint32_t slots, uint32_t capacity,
                                  const std::vector<uint64_t>* order, const Pieces* pieces, bool only_flagged) {
  size_t pixels = size_t(g.width) * size_t(g.height), scratch = size_t(slots) * capacity;
  cl::Buffer& table = rt_.buffer("composite.order", order ? order->size() * sizeof(uint64_t) : 0);
  if (order)  // blocking: the caller's table may be gone before the queue gets to a deferred copy
    cl_check(rt_.queue().enqueueWriteBuffer(table, CL_TRUE, 0, order->size() * sizeof(uint64_t), order->data()),
             "clEnqueueWriteBuffer(draw order)");
  cl_uint mode = order ? (pieces ? 2 : 1) : 0;
  const std::vector<uint8_t>* sides = pieces ? pieces->eye_front : nullptr;
  cl::Buffer& eye_front = rt_.buffer("bsp.eye_front", sides ? sides->size() : 0);
  if (sides && !sides->empty())  // blocking, as the table
    cl_check(rt_.queue().enqueueWriteBuffer(eye_front, CL_TRUE, 0, sides->size(), sides->data()),
             "clEnqueueWriteBuffer(bsp eye sides)");
  cl::Kernel k = rt_.kernel("raster_composite");
  cl_uint i = set_tile_args(k, g);
  set_args_from(k, i, rt_.buffer("pixel_count", 0), g.tiles, slots, capacity,
                rt_.buffer("frag_key", scratch * sizeof(uint64_t)), rt_.buffer("frag_color", scratch * sizeof(cl_float4)),
                rt_.buffer("frag_piece", pieces ? scratch * sizeof(uint32_t) : 0), mode, table,
                rt_.buffer("setup.key_flags", 0), pieces ? *pieces->root : rt_.buffer("bsp.none", 0),
                pieces ? *pieces->decisions : rt_.buffer("bsp.none", 0),
                pieces ? *pieces->candidates : rt_.buffer("bsp.none", 0), eye_front, key_ids_buf_,
                rt_.buffer("setup.offsets", 0), background(), rt_.buffer("image", pixels * sizeof(cl_float4)),
                cl_uint(only_flagged),
                rt_.buffer("raster.tile_stats", size_t(g.tiles) * ST_TILE_STATS * sizeof(uint32_t)));
  rt_.launch("raster.composite", k, slots, kLocalTile);
}

Pipeline::LayerResult Pipeline::raster_exact(const Geometry& g) {
  size_t pixels = size_t(g.width) * size_t(g.height);
  cl::Kernel k = rt_.kernel("raster_exact");
  cl_uint i = set_tile_args(k, g);
  set_args_from(k, i, background(), rt_.buffer("image", pixels * sizeof(cl_float4)),
                rt_.buffer("raster.tile_stats", size_t(g.tiles) * ST_TILE_STATS * sizeof(uint32_t)));
  rt_.launch("raster.exact", k, g.tiles, kLocalTile);
  return tile_results(g.tiles);
}

Pipeline::LayerResult Pipeline::raster_wboit(const Geometry& g) {
  size_t pixels = size_t(g.width) * size_t(g.height);
  cl::Kernel k = rt_.kernel("raster_wboit");
  cl_uint i = set_tile_args(k, g);
  cl_check(k.setArg(i++, background()), "clSetKernelArg");
  cl_check(k.setArg(i++, scene_.camera.near), "clSetKernelArg");
  cl_check(k.setArg(i++, scene_.camera.far), "clSetKernelArg");
  cl_check(k.setArg(i++, rt_.buffer("image", pixels * sizeof(cl_float4))), "clSetKernelArg");
  cl_check(k.setArg(i++, rt_.buffer("raster.tile_stats", size_t(g.tiles) * ST_TILE_STATS * 4)), "clSetKernelArg");
  rt_.launch("raster.wboit", k, g.tiles, kLocalTile);
  return tile_results(g.tiles);
}

Pipeline::LayerResult Pipeline::raster_kbuffer(const Geometry& g, uint32_t k_slots) {
  size_t pixels = size_t(g.width) * size_t(g.height);
  cl::Kernel k = rt_.kernel("raster_kbuffer");
  cl_uint i = set_tile_args(k, g);
  cl_check(k.setArg(i++, background()), "clSetKernelArg");
  cl_check(k.setArg(i++, cl_uint(k_slots)), "clSetKernelArg");
  cl_check(k.setArg(i++, rt_.buffer("image", pixels * sizeof(cl_float4))), "clSetKernelArg");
  cl_check(k.setArg(i++, rt_.buffer("raster.tile_stats", size_t(g.tiles) * ST_TILE_STATS * 4)), "clSetKernelArg");
  rt_.launch("raster.kbuffer", k, g.tiles, kLocalTile);
  return tile_results(g.tiles);
}

namespace {
const char* const kDualBuffers[] = {"dual.front_z", "dual.front_id", "dual.back_z", "dual.back_id",
                                    "image", "dual.front_t", "dual.back_acc"};
size_t dual_bytes(int i) { return (i == 4 || i == 6) ? sizeof(cl_float4) : 4; }
}  // namespace

void Pipeline::dual_init(const Geometry& g) {
  cl_uint pixels = cl_uint(size_t(g.width) * size_t(g.height));
  cl::Kernel k = rt_.kernel("dual_init");
  cl_check(k.setArg(0, pixels), "clSetKernelArg");
  for (int b = 0; b < 7; ++b)
    cl_check(k.setArg(cl_uint(b + 1), rt_.buffer(kDualBuffers[b], pixels * dual_bytes(b))), "clSetKernelArg");
  rt_.launch("dual.init", k, pixels, kLocal1D);
}

Pipeline::LayerResult Pipeline::raster_dual_peel(const Geometry& g) {
  size_t pixels = size_t(g.width) * size_t(g.height);
  cl::Kernel k = rt_.kernel("raster_dual_peel");
  cl_uint i = set_tile_args(k, g);
  for (int b = 0; b < 7; ++b) cl_check(k.setArg(i++, rt_.buffer(kDualBuffers[b], pixels * dual_bytes(b))), "clSetKernelArg");
  cl_check(k.setArg(i++, rt_.buffer("raster.tile_stats", size_t(g.tiles) * ST_TILE_STATS * 4)), "clSetKernelArg");
  rt_.launch("raster.dual_peel", k, g.tiles, kLocalTile);
  return tile_results(g.tiles);
}

void Pipeline::finish_dual(const Geometry& g) {
  cl_uint pixels = cl_uint(size_t(g.width) * size_t(g.height));
  cl::Kernel k = rt_.kernel("finish_dual");
  set_args(k, pixels, rt_.buffer("image", 0), rt_.buffer("dual.front_t", 0), rt_.buffer("dual.back_acc", 0),
           background());
  rt_.launch("dual.finish", k, pixels, kLocal1D);
}

}  // namespace strata::detail
