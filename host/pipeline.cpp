// strata — the stages every method shares (pipeline.hpp).
#include "pipeline.hpp"

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstring>
#include <glm/gtc/matrix_transform.hpp>

#include "fragment_lists.hpp"

namespace strata::detail {

static_assert(sizeof(StSetupTri) == 64, "StSetupTri must match its OpenCL C layout");
// setup.cl's x_record writes the record as 16 words in this order (one cache line: all a tile
// walk reads) and the planes as 9
static_assert(offsetof(StSetupTri, centres) == 32 && offsetof(StSetupTri, X) == 40 && offsetof(StSetupTri, Y) == 52,
              "StSetupTri's words as setup.cl writes them");
static_assert(sizeof(StTriPlanes) == 36 && offsetof(StTriPlanes, v0) == 24, "StTriPlanes's words as setup.cl writes them");

namespace {

constexpr uint32_t kSmallScan = 1u << 15;  // below this, one sequential work-item beats 3 launches

template <typename T>
T read_one(Runtime& rt, cl::Buffer& b, size_t index) {
  T v{};
  cl_check(rt.queue().enqueueReadBuffer(b, CL_TRUE, index * sizeof(T), sizeof(T), &v), "clEnqueueReadBuffer");
  return v;
}

glm::dvec3 d3(const Vec3& v) { return {v.x, v.y, v.z}; }

template <typename T>
cl::Buffer constant_buffer(Runtime& rt, const std::vector<T>& v, const char* what) {
  cl_int err = CL_SUCCESS;
  cl::Buffer b(rt.context(), CL_MEM_READ_ONLY | CL_MEM_COPY_HOST_PTR, v.size() * sizeof(T),
               const_cast<T*>(v.data()), &err);
  cl_check(err, (std::string("clCreateBuffer(") + what + ")").c_str());
  return b;
}

}  // namespace

glm::mat4 view_projection(const Camera& camera, int width, int height) {
  glm::dmat4 view = glm::lookAt(d3(camera.eye), d3(camera.target), d3(camera.up));
  glm::dmat4 proj = glm::perspective(glm::radians(double(camera.fov_y_deg)), double(width) / double(height),
                                     double(camera.near), double(camera.far));
  return glm::mat4(proj * view);
}

Pipeline::Pipeline(Runtime& rt, Scene scene)
    : rt_(rt), scene_(rt, std::move(scene)), fragments_(std::make_unique<FragmentLists>(*this)) {
  no_mirror_weight_ = constant_buffer(rt, std::vector<float>(std::max<size_t>(this->scene().mirrors.size(), 1), 0.0f),
                                      "no mirror reflections");
  no_mirror_images_ = constant_buffer(rt, std::vector<float>(4, 0.0f), "no mirror images");
}

Pipeline::~Pipeline() = default;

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
  cl::Buffer& sums = scan_sums_.ensure(rt_, (size_t(nblocks) + 1) * sizeof(uint32_t));
  cl::Kernel a = rt_.kernel("scan_block_sums"), b = rt_.kernel("scan_sums"), c = rt_.kernel("scan_apply");
  set_args(a, in, n, block, sums);
  rt_.launch(stage, a, nblocks, kLocal1D);
  set_args(b, sums, nblocks);
  rt_.launch(stage, b, 1, kLocalTile);
  set_args(c, in, n, block, sums, out);
  rt_.launch(stage, c, nblocks, kLocal1D);
  return read_total ? read_one<uint32_t>(rt_, out, n) : 0;
}

Pipeline::Geometry Pipeline::setup_and_bin(const glm::mat4& m, int width, int height, const StSetupParams& view_sp) {
  rt_.use_tint(device_scene().tinted());  // every view's kernels come from one program
  StSetupParams sp = view_sp;
  const cl_uint multisample = sampling_.widened() ? 1u : 0u;
  sp.sample_margin = multisample ? 128 : 0;  // samples up to 8/16 pixel off the centre
  Geometry g;
  g.width = width;
  g.height = height;
  g.tiles_x = uint32_t(width + ST_TILE - 1) / ST_TILE;
  g.tiles_y = uint32_t(height + ST_TILE - 1) / ST_TILE;
  g.tiles = g.tiles_x * g.tiles_y;

  cl::Buffer& mvp = mvp_.ensure(rt_, sizeof(float) * 16);
  frame_mvp_ = m;  // deferred copies read host memory later: keep it alive in the pipeline
  cl_check(rt_.queue().enqueueWriteBuffer(mvp, CL_FALSE, 0, sizeof(float) * 16, &frame_mvp_[0][0]),
           "clEnqueueWriteBuffer(mvp)");
  cl::Buffer& stats = setup_stats_.ensure(rt_, sizeof(uint32_t) * ST_STAT_COUNT);
  static const uint32_t zeros[ST_STAT_COUNT] = {};
  cl_check(rt_.queue().enqueueWriteBuffer(stats, CL_FALSE, 0, sizeof zeros, zeros), "clEnqueueWriteBuffer(stats)");

  // Setup: the vertex table through the view, then count, scan, emit — the output is exactly the
  // accepted triangles, in key-id order (counts and offsets are indexed by key id), so every
  // tile's bin is in key-id order.
  const uint32_t triangles = scene().triangle_count();
  const size_t row_width = rt_.info().row_width;
  const cl_uint vstride = scene_.vertex_stride();
  cl::Buffer& verts = setup_vertices_.ensure(rt_, size_t(vstride) * sizeof(cl_float4));
  cl::Kernel k = rt_.kernel("setup_vertices");
  set_args(k, scene_.vertices(), vstride, mvp, width, height, sp, verts);
  rt_.launch("setup.vertices", k, vstride / row_width, kLocalSetup);  // setup.cl: blocks of row width
  cl::Buffer& counts = setup_counts_.ensure(rt_, size_t(triangles) * sizeof(uint32_t));
  cl::Buffer& offsets = setup_offsets_.ensure(rt_, (size_t(triangles) + 1) * sizeof(uint32_t));
  k = rt_.kernel("setup_count");
  set_args(k, verts, scene_.corners(), scene_.positions(), triangles, mvp, width, height, sp, counts, stats,
           key_flags_.ensure(rt_, size_t(triangles) * sizeof(uint32_t)));
  rt_.launch("setup.count", k, (size_t(triangles) + row_width - 1) / row_width, kLocalSetup);
  uint64_t total = scan("setup.scan", counts, triangles, offsets);
  g.setup_triangles = uint32_t(total);
  cl::Buffer& tris = triangles_.ensure(rt_, size_t(total) * sizeof(StSetupTri));
  const cl_uint with_planes = records_have_planes() ? 1 : 0;  // else a 16-byte buffer no kernel reads
  cl::Buffer& planes = triangle_planes_.ensure(rt_, with_planes ? size_t(total) * sizeof(StTriPlanes) : 0);
  cl::Buffer& work = bin_work_.ensure(rt_, std::max<size_t>(total, 1) * sizeof(uint32_t));
  cl::Buffer& spans = bin_spans_.ensure(rt_, std::max<size_t>(total, 1) * sizeof(cl_uint2));
  cl::Buffer& record_key = setup_record_key_.ensure(rt_, std::max<size_t>(total, 1) * sizeof(uint32_t));
  k = rt_.kernel("setup_record_keys");
  set_args(k, offsets, triangles, record_key);
  rt_.launch("setup.keys", k, (size_t(triangles) + 255) / 256, kLocalTile);  // setup.cl: 256 key ids a work-item
  cl::Buffer& touch = bin_touch_.ensure(rt_, std::max<size_t>(total, 1));  // binning.cl: bin_count's touch bits
  k = rt_.kernel("setup_emit");
  const cl_uint work_cap = cl_uint(std::max<uint64_t>(1, 0xffffffffull / std::max<uint64_t>(total, 1)));
  set_args(k, verts, scene_.corners(), scene_.positions(), g.setup_triangles, mvp, width, height, sp, record_key,
           offsets, tris, planes, work, spans, work_cap, touch, with_planes);
  rt_.launch("setup.emit", k, (size_t(total) + row_width - 1) / row_width, kLocalSetup);
  cl_check(rt_.queue().enqueueReadBuffer(stats, CL_FALSE, 0, sizeof frame_counters_, frame_counters_),
           "clEnqueueReadBuffer(setup counters)");

  // Binning: contiguous chunks of triangles, one work-item each, so tile lists keep setup
  // (key-id) order with no atomics. 16 chunks (fewer only for fewer triangles) of about equal
  // work, the tiles their bounding boxes span: a few large triangles can touch thousands of
  // tiles, so even small scenes are spread over the threads, while the chunks × tiles counter
  // matrix stays small.
  uint32_t chunks = std::clamp<uint32_t>(g.setup_triangles, 1, 16);
  cl::Buffer& work_start = bin_work_start_.ensure(rt_, (size_t(g.setup_triangles) + 1) * sizeof(uint32_t));
  scan("bin.work", work, g.setup_triangles, work_start, false);
  cl::Buffer& bounds = bin_bounds_.ensure(rt_, (size_t(chunks) + 1) * sizeof(uint32_t));
  k = rt_.kernel("bin_bounds");
  set_args(k, work_start, g.setup_triangles, chunks, bounds);
  rt_.launch("bin.bounds", k, chunks + 1, kLocalTile);
  size_t cells = size_t(chunks) * g.tiles;
  cl::Buffer& bin_counts = bin_counts_.ensure(rt_, cells * sizeof(uint32_t));
  cl::Buffer& totals = bin_totals_.ensure(rt_, size_t(g.tiles) * sizeof(uint32_t));
  cl::Buffer& tile_start = tile_start_.ensure(rt_, (size_t(g.tiles) + 1) * sizeof(uint32_t));
  const cl::Buffer& tile_mask = view_.tile_mask ? *view_.tile_mask : no_mirror_images_;
  const cl_uint use_mask = view_.tile_mask ? 1 : 0;
  k = rt_.kernel("bin_count");
  set_args(k, tris, spans, bounds, g.tiles_x, g.tiles, tile_mask, use_mask, multisample, bin_counts, touch);
  rt_.launch("bin.count", k, chunks, kLocalTile);  // also zeroes each chunk's counters
  k = rt_.kernel("bin_offsets");
  set_args(k, bin_counts, chunks, g.tiles, totals);
  rt_.launch("bin.offsets", k, (g.tiles + 15) / 16, kLocalTile);  // binning.cl: 16 tiles a work-item
  g.bin_entries = scan("bin.scan", totals, g.tiles, tile_start);
  cl::Buffer& bins = bin_entries_.ensure(rt_, size_t(g.bin_entries) * sizeof(uint32_t));
  k = rt_.kernel("bin_fill");
  set_args(k, tris, spans, bounds, g.tiles_x, g.tiles, tile_mask, use_mask, multisample, touch, bin_counts, tile_start,
           bins);
  rt_.launch("bin.fill", k, g.setup_triangles ? chunks : 0, kLocalTile);
  std::memcpy(g.counters, frame_counters_, sizeof g.counters);  // complete: the bin scan's read waited
  return g;
}

cl_uint Pipeline::set_tile_args(cl::Kernel& k, const Geometry& g) {
  set_args(k, triangles_.get(rt_), bin_entries_.get(rt_), tile_start_.get(rt_), g.tiles_x, g.width, g.height);
  set_shade_args(k, 6, g);
  return 6 + ST_SHADE_ARG_COUNT;
}

Pipeline::TileResults Pipeline::tile_results(const Geometry& g) {
  std::vector<uint32_t> s(size_t(g.tiles) * ST_TILE_STATS);
  cl_check(rt_.queue().enqueueReadBuffer(tile_stats(g), CL_TRUE, 0, s.size() * 4, s.data()),
           "clEnqueueReadBuffer(tile stats)");
  TileResults r;
  for (uint32_t t = 0; t < g.tiles; ++t) {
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
  const Vec4& bg = scene().background;
  return {{bg.x * bg.w, bg.y * bg.w, bg.z * bg.w, bg.w}};
}

Pipeline::TileResults Pipeline::raster_layer(const Geometry& g, const StLayerParams& params, const std::string& stage,
                                             const LayerTargets& to) {
  StLayerParams lp = params;
  cl_float4 bg = background();
  lp.bg_r = bg.s[0];
  lp.bg_g = bg.s[1];
  lp.bg_b = bg.s[2];
  lp.bg_a = bg.s[3];
  auto or_unused = [&](cl::Buffer* b) -> cl::Buffer& { return b ? *b : unused(); };
  return tile_pass("raster_layer", stage.c_str(), g, lp, or_unused(to.image), or_unused(to.transmittance),
                   or_unused(to.layer_z), or_unused(to.layer_id), or_unused(to.keys));
}

glm::vec3 Pipeline::view_eye() const {
  const Vec3& c = scene().camera.eye;
  return view_.has_eye ? view_.eye : glm::vec3(c.x, c.y, c.z);
}

void Pipeline::set_shade_args(cl::Kernel& k, cl_uint first, const Geometry& g) {
  glm::vec3 e = view_eye();
  const DeviceScene::EnvironmentView env = scene_.environment_view();
  StShadeParams params{e.x,       e.y,      e.z, scene_.light_count(), env.kind, env.width, env.height, env.intensity,
                       g.width,   g.height, sampling_.shade_dx, sampling_.shade_dy};
  cl_uint i = first;
  const cl::Buffer* weight = view_.mirror_weight ? view_.mirror_weight : &no_mirror_weight_;
  const cl::Buffer* images = view_.mirror_images ? view_.mirror_images : &no_mirror_images_;
  const cl::Buffer* planes = &triangle_planes_.get(rt_);  // the records' barycentric planes
  for (const cl::Buffer* b : {planes, &scene_.positions(), &scene_.normals(), &scene_.key_materials(), &scene_.materials(),
                             &scene_.lights(), env.buffer, &scene_.key_mirrors(), weight, images, &scene_.uvs(),
                             &scene_.textures(), &scene_.texels()})
    cl_check(k.setArg(i++, *b), "clSetKernelArg(shade inputs)");
  cl_check(k.setArg(i++, params), "clSetKernelArg(shade params)");
  if (i != first + ST_SHADE_ARG_COUNT)
    throw Error("internal: SHADE_INPUT_ARGS has ST_SHADE_ARG_COUNT arguments", ErrorKind::Internal);
}

}  // namespace strata::detail
