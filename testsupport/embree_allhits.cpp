// Embree 3 all-hits exact compositor. See embree_allhits.hpp.
#include "embree_allhits.hpp"

#include <embree3/rtcore.h>

#include <algorithm>
#include <array>
#include <atomic>
#include <chrono>
#include <cmath>
#include <glm/glm.hpp>
#include <stdexcept>
#include <string>
#include <thread>

#include "strata/renderer.hpp"

namespace strata::bench {

namespace {

struct HitRec {
  float t;
  unsigned prim;
};

// The intersect context of one 8-ray packet: the filter appends each candidate to the list of
// its ray (found by the ray's id, 0..7, so it is right however Embree splits the packet) and
// rejects it, so that traversal goes on to the next triangle.
struct AllHitsContext {
  RTCIntersectContext base;
  std::vector<HitRec>* lists;
};

void record_and_reject(const RTCFilterFunctionNArguments* args) {
  const auto* ctx = reinterpret_cast<const AllHitsContext*>(args->context);
  for (unsigned i = 0; i < args->N; ++i) {
    if (args->valid[i] == 0) continue;
    unsigned id = RTCRayN_id(args->ray, args->N, i);
    ctx->lists[id].push_back({RTCRayN_tfar(args->ray, args->N, i), RTCHitN_primID(args->hit, args->N, i)});
    args->valid[i] = 0;
  }
}

double ms_since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
}

}  // namespace

struct EmbreeAllHits::Impl {
  RTCDevice device = nullptr;
  RTCScene bvh = nullptr;
  Camera camera;
  Vec4 background{0, 0, 0, 0};
  std::vector<glm::vec4> color;  // per triangle: straight rgb, alpha
  unsigned threads = 1;
  double build_ms = 0;
  std::string error;

  static void on_error(void* user, RTCError code, const char* message) {
    auto* self = static_cast<Impl*>(user);
    if (self->error.empty())
      self->error = "Embree error " + std::to_string(int(code)) + (message ? std::string(": ") + message : "");
  }
  void check(const char* what) {
    if (!error.empty()) throw std::runtime_error(std::string("EmbreeAllHits: ") + what + ": " + error);
  }
  ~Impl() {
    if (bvh) rtcReleaseScene(bvh);
    if (device) rtcReleaseDevice(device);
  }
};

EmbreeAllHits::EmbreeAllHits(const Scene& s, unsigned threads) : impl_(std::make_unique<Impl>()) {
  Impl& I = *impl_;
  I.camera = s.camera;
  I.background = s.background;
  I.threads = threads ? threads : std::max(1u, std::thread::hardware_concurrency());
  const uint32_t n = s.triangle_count();
  I.color.resize(n);
  for (uint32_t t = 0; t < n; ++t) {
    const Material& m = s.materials[s.triangle_material[t]];
    I.color[t] = {m.color.x, m.color.y, m.color.z, m.alpha};
  }
  auto t0 = std::chrono::steady_clock::now();
  I.device = rtcNewDevice("verbose=0");
  if (!I.device)
    throw std::runtime_error("EmbreeAllHits: rtcNewDevice failed (Embree error " +
                             std::to_string(int(rtcGetDeviceError(nullptr))) + ")");
  rtcSetDeviceErrorFunction(I.device, &Impl::on_error, &I);
  I.bvh = rtcNewScene(I.device);
  rtcSetSceneFlags(I.bvh, RTC_SCENE_FLAG_ROBUST);
  rtcSetSceneBuildQuality(I.bvh, RTC_BUILD_QUALITY_HIGH);
  if (n > 0) {
    RTCGeometry g = rtcNewGeometry(I.device, RTC_GEOMETRY_TYPE_TRIANGLE);
    auto* vb = static_cast<float*>(
        rtcSetNewGeometryBuffer(g, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT3, 3 * sizeof(float), size_t(n) * 3));
    auto* ib = static_cast<unsigned*>(
        rtcSetNewGeometryBuffer(g, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT3, 3 * sizeof(unsigned), n));
    I.check("geometry buffers");
    for (size_t v = 0; v < size_t(n) * 3; ++v) {
      vb[3 * v] = s.positions[v].x;
      vb[3 * v + 1] = s.positions[v].y;
      vb[3 * v + 2] = s.positions[v].z;
      ib[v] = unsigned(v);
    }
    rtcSetGeometryIntersectFilterFunction(g, &record_and_reject);
    rtcCommitGeometry(g);
    rtcAttachGeometryByID(I.bvh, g, 0);
    rtcReleaseGeometry(g);
  }
  rtcCommitScene(I.bvh);
  I.check("BVH build");
  I.build_ms = ms_since(t0);
}

EmbreeAllHits::~EmbreeAllHits() = default;
double EmbreeAllHits::build_ms() const { return impl_->build_ms; }
unsigned EmbreeAllHits::threads() const { return impl_->threads; }

EmbreeAllHits::Frame EmbreeAllHits::render(int w, int h, bool keep_hits) {
  Impl& I = *impl_;
  Frame f;
  f.rgba.assign(size_t(w) * size_t(h) * 4, 0.0f);
  f.tie.assign(size_t(w) * size_t(h), 0);
  f.count.assign(size_t(w) * size_t(h), 0);
  auto t0 = std::chrono::steady_clock::now();
  // The scene's view-projection (as strata rounds it to float), inverted in double.
  std::array<float, 16> vp = view_projection(I.camera, w, h);
  glm::dmat4 m;
  for (int c = 0; c < 4; ++c)
    for (int r = 0; r < 4; ++r) m[c][r] = double(vp[size_t(4 * c + r)]);
  const glm::dmat4 inv = glm::inverse(m);
  auto unproject = [&](double x, double y, double z) {
    glm::dvec4 p = inv * glm::dvec4(x, y, z, 1.0);
    return glm::dvec3(p) / p.w;
  };
  const glm::vec4 bg(I.background.x * I.background.w, I.background.y * I.background.w,
                     I.background.z * I.background.w, I.background.w);
  std::vector<std::vector<uint32_t>> kept(keep_hits ? size_t(w) * size_t(h) : 0);
  const int blocks_x = (w + 7) / 8;
  const int blocks = blocks_x * h;
  std::atomic<int> next{0};
  std::atomic<uint64_t> total_hits{0};
  std::atomic<uint32_t> max_hits{0};
  auto worker = [&] {
    std::vector<HitRec> lists[8];
    AllHitsContext ctx;
    rtcInitIntersectContext(&ctx.base);
    ctx.base.flags = RTC_INTERSECT_CONTEXT_FLAG_COHERENT;
    ctx.lists = lists;
    uint64_t hits = 0;
    uint32_t most = 0;
    for (int blk; (blk = next.fetch_add(1, std::memory_order_relaxed)) < blocks;) {
      const int j = blk / blocks_x, i0 = (blk % blocks_x) * 8;
      alignas(32) int valid[8];
      RTCRayHit8 rh;
      for (int k = 0; k < 8; ++k) {
        const int i = i0 + k;
        valid[k] = i < w ? -1 : 0;
        const double x = 2.0 * (double(std::min(i, w - 1)) + 0.5) / double(w) - 1.0;
        const double y = 1.0 - 2.0 * (double(j) + 0.5) / double(h);
        const glm::dvec3 pn = unproject(x, y, -1.0), pf = unproject(x, y, 1.0), d = pf - pn;
        rh.ray.org_x[k] = float(pn.x);
        rh.ray.org_y[k] = float(pn.y);
        rh.ray.org_z[k] = float(pn.z);
        rh.ray.dir_x[k] = float(d.x);
        rh.ray.dir_y[k] = float(d.y);
        rh.ray.dir_z[k] = float(d.z);
        rh.ray.tnear[k] = 0.0f;
        rh.ray.tfar[k] = 1.0f;
        rh.ray.time[k] = 0.0f;
        rh.ray.mask[k] = ~0u;
        rh.ray.id[k] = unsigned(k);
        rh.ray.flags[k] = 0;
        rh.hit.geomID[k] = RTC_INVALID_GEOMETRY_ID;
        rh.hit.primID[k] = RTC_INVALID_GEOMETRY_ID;
        rh.hit.instID[0][k] = RTC_INVALID_GEOMETRY_ID;
        lists[k].clear();
      }
      rtcIntersect8(valid, I.bvh, &ctx.base, &rh);
      for (int k = 0; k < 8 && i0 + k < w; ++k) {
        std::vector<HitRec>& L = lists[k];
        // a primitive reported twice (a ray along a BVH split) counts once
        std::sort(L.begin(), L.end(), [](const HitRec& a, const HitRec& b) {
          return a.prim != b.prim ? a.prim < b.prim : a.t < b.t;
        });
        L.erase(std::unique(L.begin(), L.end(), [](const HitRec& a, const HitRec& b) { return a.prim == b.prim; }),
                L.end());
        std::sort(L.begin(), L.end(),
                  [](const HitRec& a, const HitRec& b) { return a.t != b.t ? a.t < b.t : a.prim < b.prim; });
        glm::vec4 c(0.0f);
        float T = 1.0f;
        bool tie = false;
        for (size_t q = 0; q < L.size(); ++q) {
          const glm::vec4& col = I.color[L[q].prim];
          const float wa = T * col.a;
          c += glm::vec4(wa * col.r, wa * col.g, wa * col.b, wa);
          T *= 1.0f - col.a;
          if (q > 0 && L[q].t == L[q - 1].t) tie = true;
        }
        c += T * bg;
        const size_t p = size_t(j) * size_t(w) + size_t(i0 + k);
        f.rgba[4 * p] = c.r;
        f.rgba[4 * p + 1] = c.g;
        f.rgba[4 * p + 2] = c.b;
        f.rgba[4 * p + 3] = c.a;
        f.tie[p] = tie;
        f.count[p] = uint32_t(L.size());
        if (keep_hits) {
          for (const HitRec& hr : L) kept[p].push_back(hr.prim);
          std::sort(kept[p].begin(), kept[p].end());
        }
        hits += L.size();
        most = std::max(most, uint32_t(L.size()));
      }
    }
    total_hits += hits;
    for (uint32_t cur = max_hits.load(); most > cur && !max_hits.compare_exchange_weak(cur, most);) {
    }
  };
  std::vector<std::thread> pool;
  for (unsigned t = 1; t < I.threads; ++t) pool.emplace_back(worker);
  worker();
  for (auto& t : pool) t.join();
  f.ms = ms_since(t0);
  if (keep_hits) {
    f.offset.resize(kept.size());
    for (size_t p = 0; p < kept.size(); ++p) {
      f.offset[p] = f.prims.size();
      f.prims.insert(f.prims.end(), kept[p].begin(), kept[p].end());
    }
  }
  I.check("rtcIntersect8");
  f.hits = total_hits;
  f.max_hits = max_hits;
  return f;
}

}  // namespace strata::bench
