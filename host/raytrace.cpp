// strata — the ray-traced reference for reflections: an Embree BVH, the rasterizer's camera,
// shade.cl's model in double, recursive mirror and reflective-material reflection.
// See raytrace.hpp for the semantics.
#include "raytrace.hpp"

#include <embree3/rtcore.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstring>
#include <glm/glm.hpp>
#include <glm/gtc/matrix_transform.hpp>
#include <limits>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include "environment_map.hpp"
#include "strata/error.hpp"
#include "strata/scene.hpp"
#include "shared.h"
#include "texture.hpp"

namespace strata::detail {

namespace {

using dvec3 = glm::dvec3;

dvec3 d3(const Vec3& v) { return {double(v.x), double(v.y), double(v.z)}; }

bool finite(const Vec3& v) { return std::isfinite(v.x) && std::isfinite(v.y) && std::isfinite(v.z); }

// The intersect context of one ray: Embree passes it to the filter, which rejects the triangle
// the ray starts on (a ray leaving a planar triangle can never hit it again, so this is exact).
// With `hits` set, every other candidate is recorded (its primitive and Embree's float t, u, v)
// and rejected too, so that traversal goes on to the next: the ray's every hit.
struct CandidateHit {
  unsigned prim;
  float t, u, v;
};
struct SkipContext {
  RTCIntersectContext base;
  unsigned skip;
  std::vector<CandidateHit>* hits;
};

void skip_filter(const RTCFilterFunctionNArguments* args) {
  const auto* ctx = reinterpret_cast<const SkipContext*>(args->context);
  for (unsigned i = 0; i < args->N; ++i) {
    if (args->valid[i] == 0) continue;
    unsigned prim = RTCHitN_primID(args->hit, args->N, i);
    if (prim == ctx->skip) {
      args->valid[i] = 0;
    } else if (ctx->hits) {
      ctx->hits->push_back({prim, RTCRayN_tfar(args->ray, args->N, i), RTCHitN_u(args->hit, args->N, i),
                            RTCHitN_v(args->hit, args->N, i)});
      args->valid[i] = 0;
    }
  }
}

struct Hit {
  uint32_t prim = ~0u;
  double t = 0, u = 0, v = 0;
};

// The per-pixel random numbers of glossy sampling (splitmix64): deterministic per pixel.
struct Rng {
  uint64_t s;
  uint64_t next() {
    uint64_t z = (s += 0x9E3779B97F4A7C15ull);
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
    return z ^ (z >> 31);
  }
  double uniform() { return double(next() >> 11) * (1.0 / 9007199254740992.0); }
};

}  // namespace

struct RayTracer::Impl {
  Scene scene;
  RTCDevice device = nullptr;
  RTCScene bvh = nullptr;
  double build_ms = 0;
  std::vector<int32_t> tri_mirror;   // per triangle: the index of the mirror it belongs to, or −1
  std::vector<uint32_t> key_id;      // per triangle: its key id (the tie-break of equal depths)
  TexturePool textures;              // the kernels' mip chains, sampled as they sample them
  std::vector<dvec3> mirror_normal;  // unit plane normals
  EnvironmentSampler env_sampler;
  bool env_box = false;  // misses see the environment box-projected
  EnvironmentBox box{};

  mutable std::mutex error_mutex;
  std::string error;  // Embree's first error message, reported by check()

  static void on_error(void* user, RTCError code, const char* message) {
    auto* self = static_cast<Impl*>(user);
    std::lock_guard<std::mutex> lock(self->error_mutex);
    if (self->error.empty())
      self->error = "Embree error " + std::to_string(int(code)) + (message ? std::string(": ") + message : "");
  }

  void check(const char* what) const {
    std::lock_guard<std::mutex> lock(error_mutex);
    if (!error.empty()) throw Error(scene.source + ": ray tracer: " + what + ": " + error);
  }

  ~Impl() {
    if (bvh) rtcReleaseScene(bvh);
    if (device) rtcReleaseDevice(device);
  }

  // Hit `prim` of the ray o + t·d with the barycentrics and distance recomputed in double
  // (Möller–Trumbore along the exact ray; Embree's float t, u, v where that is degenerate).
  Hit refine(unsigned prim, const dvec3& o, const dvec3& d, float t, float u, float v) const {
    Hit h;
    h.prim = prim;
    size_t b = 3 * size_t(prim);
    dvec3 p0 = d3(scene.positions[b]), e1 = d3(scene.positions[b + 1]) - p0, e2 = d3(scene.positions[b + 2]) - p0;
    dvec3 pv = glm::cross(d, e2);
    double det = glm::dot(e1, pv);
    if (std::abs(det) > 0) {
      dvec3 tv = o - p0, qv = glm::cross(tv, e1);
      h.u = glm::dot(tv, pv) / det;
      h.v = glm::dot(d, qv) / det;
      h.t = glm::dot(e2, qv) / det;
    }
    if (!(std::abs(det) > 0) || !std::isfinite(h.u + h.v + h.t)) {
      h.u = double(u);
      h.v = double(v);
      h.t = double(t);
    }
    return h;
  }

  // Every hit along o + t·d, t in (tnear, tfar), but on triangle `skip`, in the depth key's order:
  // by distance, and equal distances (to a relative 10⁻⁷, what float depths resolve) by key id.
  std::vector<Hit> all_hits(const dvec3& o, const dvec3& d, double tnear, double tfar, unsigned skip) const {
    std::vector<CandidateHit> found;
    SkipContext ctx;
    rtcInitIntersectContext(&ctx.base);
    ctx.skip = skip;
    ctx.hits = &found;
    RTCRayHit rh;
    rh.ray.org_x = float(o.x);
    rh.ray.org_y = float(o.y);
    rh.ray.org_z = float(o.z);
    rh.ray.dir_x = float(d.x);
    rh.ray.dir_y = float(d.y);
    rh.ray.dir_z = float(d.z);
    rh.ray.tnear = float(tnear);
    rh.ray.tfar = tfar >= double(std::numeric_limits<float>::max()) ? std::numeric_limits<float>::infinity()
                                                                    : float(tfar);
    rh.ray.time = 0;
    rh.ray.mask = ~0u;
    rh.ray.id = 0;
    rh.ray.flags = 0;
    rh.hit.geomID = RTC_INVALID_GEOMETRY_ID;
    rh.hit.primID = RTC_INVALID_GEOMETRY_ID;
    rh.hit.instID[0] = RTC_INVALID_GEOMETRY_ID;
    rtcIntersect1(bvh, &ctx.base, &rh);
    std::sort(found.begin(), found.end(), [](const CandidateHit& a, const CandidateHit& b) { return a.prim < b.prim; });
    found.erase(std::unique(found.begin(), found.end(),
                            [](const CandidateHit& a, const CandidateHit& b) { return a.prim == b.prim; }),
                found.end());
    std::vector<Hit> hits;
    hits.reserve(found.size());
    for (const CandidateHit& c : found) hits.push_back(refine(c.prim, o, d, c.t, c.u, c.v));
    std::sort(hits.begin(), hits.end(), [&](const Hit& a, const Hit& b) {
      if (std::abs(a.t - b.t) > 1e-7 * std::max(std::abs(a.t), std::abs(b.t))) return a.t < b.t;
      return key_id[a.prim] < key_id[b.prim];
    });
    return hits;
  }

  // A primary ray's neighbours ε pixels to either side along x and y (their
  // directions), from which a textured hit takes its texture coordinates' derivatives.
  struct Footprint {
    dvec3 dx_minus, dx_plus, dy_minus, dy_plus;
    double eps;  // the offset, in pixels
  };

  // The barycentrics (u, v) where the ray o + t·d meets the plane of triangle `prim`.
  glm::dvec2 plane_barycentrics(unsigned prim, const dvec3& o, const dvec3& d) const {
    size_t b = 3 * size_t(prim);
    dvec3 p0 = d3(scene.positions[b]), e1 = d3(scene.positions[b + 1]) - p0, e2 = d3(scene.positions[b + 2]) - p0;
    dvec3 pv = glm::cross(d, e2);
    double det = glm::dot(e1, pv);
    if (!(std::abs(det) > 0)) return {0, 0};
    dvec3 tv = o - p0, qv = glm::cross(tv, e1);
    return {glm::dot(tv, pv) / det, glm::dot(d, qv) / det};
  }

  // The material's base colour and alpha at hit h: its own times its texture's texel (sampled
  // as the kernels sample it, the level from the footprint's derivatives; level 0 without a
  // footprint), then its alpha test.
  glm::dvec4 base_colour(const Hit& h, const Material& m, const dvec3& origin, const Footprint* fp) const {
    glm::dvec4 b(d3(m.color), double(m.alpha));
    if (m.texture >= 0) {
      size_t k = 3 * size_t(h.prim);
      auto st = [&](double u, double v) {
        if (scene.uvs.empty()) return glm::dvec2(0.0);
        glm::dvec2 q0(scene.uvs[k].x, scene.uvs[k].y), q1(scene.uvs[k + 1].x, scene.uvs[k + 1].y),
            q2(scene.uvs[k + 2].x, scene.uvs[k + 2].y);
        return (q0 + u * (q1 - q0)) + v * (q2 - q0);
      };
      glm::dvec2 c = st(h.u, h.v), ddx(0.0), ddy(0.0);
      if (fp) {
        auto at = [&](const dvec3& dir) {
          glm::dvec2 bc = plane_barycentrics(h.prim, origin, dir);
          return st(bc.x, bc.y);
        };
        ddx = (at(fp->dx_plus) - at(fp->dx_minus)) / (2.0 * fp->eps);
        ddy = (at(fp->dy_plus) - at(fp->dy_minus)) / (2.0 * fp->eps);
      }
      glm::vec4 x = sample_texture(textures, uint32_t(m.texture), float(c.x), float(c.y), float(ddx.x), float(ddx.y),
                                   float(ddy.x), float(ddy.y));
      b *= glm::dvec4(x);
    }
    if (m.alpha_cutoff >= 0.0f) b.a = b.a >= double(m.alpha_cutoff) ? 1.0 : 0.0;
    return b;
  }

  // kernels/shade.cl's model (straight RGB) at hit h of a ray from `origin` in direction `d`,
  // and its alpha; also returns the shading normal (flipped towards the ray) and the geometric
  // one (unit, towards the side the ray came from) and the hit point.
  dvec3 shade(const Hit& h, const dvec3& origin, const dvec3& d, const Footprint* fp, dvec3& P, dvec3& N, dvec3& G,
              double& alpha) const {
    const Scene& s = scene;
    size_t b = 3 * size_t(h.prim);
    auto attr = [&](const std::vector<Vec3>& a) {
      dvec3 a0 = d3(a[b]), a1 = d3(a[b + 1]), a2 = d3(a[b + 2]);
      return (a0 + h.u * (a1 - a0)) + h.v * (a2 - a0);
    };
    P = attr(s.positions);
    N = attr(s.normals);
    double len = glm::length(N);
    N = len > 0 ? N / len : dvec3(0);
    dvec3 p0 = d3(s.positions[b]);
    G = glm::cross(d3(s.positions[b + 1]) - p0, d3(s.positions[b + 2]) - p0);
    double glen = glm::length(G);
    G = glen > 0 ? G / glen : dvec3(0);
    if (glm::dot(G, d) > 0) {  // two-sided: seen from its back
      N = -N;
      G = -G;
    }
    const Material& m = s.materials[s.triangle_material[h.prim]];
    glm::dvec4 bc = base_colour(h, m, origin, fp);
    alpha = bc.a;
    dvec3 base(bc);
    if (m.model != ShadingModel::Phong) return base;
    dvec3 toeye = origin - P;
    double elen = glm::length(toeye);
    dvec3 V = elen > 0 ? toeye / elen : dvec3(0);
    dvec3 c = double(m.ambient) * base;
    for (const Light& l : s.lights) {
      dvec3 L;
      if (l.type == LightType::Point) {
        L = d3(l.position) - P;
      } else {
        L = -d3(l.direction);
      }
      double llen = glm::length(L);
      L = llen > 0 ? L / llen : dvec3(0);
      double ndl = glm::dot(N, L);
      if (!(ndl > 0)) continue;
      double diff = double(m.diffuse) * ndl, spec = 0;
      if (m.specular > 0.0f) {
        dvec3 R = 2.0 * ndl * N - L;  // the law of reflection
        double rv = glm::dot(R, V);
        if (rv > 0) spec = double(m.specular) * std::pow(rv, double(m.shininess));
      }
      c += (diff * base + spec) * d3(l.color);
    }
    return c;
  }

  // What a ray o + t·d (t in (tnear, tfar)) sees, with `depth` reflections left: its every hit
  // composited front to back in the key's order (acc += T·(α·c, α), T ·= 1 − α; per colour
  // channel T ·= (1 − α)·Material::transmittance, the coloured transmission), each hit's
  // straight colour c its local shading or, on a mirror's front and on a reflective material,
  // k·R + (1 − k)·local for the reflected ray's premultiplied R; what is left (T) sees the
  // background — or, for a reflected ray in a scene with a (static) environment, the
  // environment, kept as a term `env` of weight T to be sampled on the device afterwards (its
  // colour only counts: R's alpha is not used).
  struct EnvTerm {
    dvec3 w;  // per channel: a transmittance or a Fresnel term colours it
    dvec3 org, dir;
  };
  struct Traced {
    glm::dvec4 c{0.0};  // premultiplied, without the environment terms
    std::vector<EnvTerm> env;
  };
  // Glossy reflection at hit P (shading normal N, geometric G) of a ray along d, for a material of
  // reflectivity k: the reflected colour Σ wᵢ·Rᵢ and its weight K per channel (the colour is then
  // Σ wᵢ·Rᵢ + (1 − K)·local), the reflected rays' environment terms added to `env` with weight
  // `scale`·wᵢ. GGX half vectors h around N (α = roughness²), l = 2(v·h)h − v, and per sample
  // gᵢ = G2(n·v, n·l)·(v·h)/((n·h)(n·v)) (the BRDF·cos over the pdf, without F): with F0,
  // wᵢ = k·F(v·h)·gᵢ/S and K = Σ wᵢ (the split sum's F0·A + B, estimated); without, the lobe's
  // average wᵢ = k·gᵢ/Σg and K = k. Roughness 0 is the mirror ray, F Schlick's at n·v.
  // `f0` null: no Fresnel (a planar mirror's). The reflected rays carry path weight `ray_weight`.
  dvec3 glossy(double roughness, const dvec3* f0p, double k, const dvec3& P, const dvec3& N, const dvec3& G,
               const dvec3& d, unsigned prim, int depth, const double bg[4], double ray_weight, double tolerance,
               int samples, Rng& rng, const dvec3& scale, std::vector<EnvTerm>& env, dvec3& K) const {
    const dvec3 V = -d;
    const double nv = glm::dot(N, V), nvc = std::clamp(nv, 1e-6, 1.0);
    const bool with_f0 = f0p != nullptr;
    const dvec3 f0 = with_f0 ? *f0p : dvec3(0);
    const double weight = ray_weight;
    const double ps = std::max({1.0, std::abs(P.x), std::abs(P.y), std::abs(P.z)});
    const dvec3 q = P + (1e-6 * ps) * G;  // off the surface, on the side the ray came from
    const double inf = std::numeric_limits<double>::infinity();
    struct Sample {
      dvec3 w;
      Traced r;
    };
    std::vector<Sample> taken;
    double gsum = 0;
    if (roughness > 0) {
      const double alpha = roughness * roughness, a2 = alpha * alpha;
      const dvec3 up = std::abs(N.z) < 0.999 ? dvec3(0, 0, 1) : dvec3(1, 0, 0);
      const dvec3 tx = glm::normalize(glm::cross(up, N)), ty = glm::cross(N, tx);
      const int S = std::max(samples, 1);
      const double u1 = rng.uniform(), u2 = rng.uniform();  // the pixel's rotation of the points
      for (int i = 0; i < S; ++i) {
        double x1 = double(i) / S + u1, x2 = radical_inverse(uint32_t(i)) + u2;
        x1 -= std::floor(x1);
        x2 -= std::floor(x2);
        double ct = std::sqrt((1.0 - x1) / (1.0 + (a2 - 1.0) * x1)), st = std::sqrt(std::max(0.0, 1.0 - ct * ct));
        double phi = 2.0 * 3.14159265358979323846 * x2;
        dvec3 h = glm::normalize(tx * (st * std::cos(phi)) + ty * (st * std::sin(phi)) + N * ct);
        double vh = glm::dot(V, h);
        dvec3 l = 2.0 * vh * h - V;
        double nl = glm::dot(N, l);
        if (!(nl > 0) || !(vh > 0) || !(glm::dot(l, G) > 0)) continue;
        double g = ggx_smith_g2(nvc, nl, alpha) * vh / (ct * nvc);
        if (!(g > 0) || !std::isfinite(g)) continue;
        dvec3 w = with_f0 ? k * (f0 + (1.0 - f0) * std::pow(1.0 - vh, 5.0)) * (g / S) : dvec3(g);
        gsum += g;
        taken.push_back({w, trace(q, glm::normalize(l), 0.0, inf, prim, depth - 1, false, bg, weight, tolerance,
                                  nullptr, 1, &rng)});
      }
    }
    if (taken.empty() || !(gsum > 0)) {  // roughness 0, or no sample above the surface: the mirror ray
      taken.clear();
      dvec3 r = d - 2.0 * glm::dot(d, N) * N;
      double rlen = glm::length(r);
      if (!(rlen > 0)) {
        K = dvec3(0);
        return dvec3(0);
      }
      dvec3 w(k);
      if (with_f0) w = k * (f0 + (1.0 - f0) * std::pow(1.0 - std::clamp(nv, 0.0, 1.0), 5.0));
      taken.push_back({w, trace(q, r / rlen, 0.0, inf, prim, depth - 1, false, bg, weight, tolerance, nullptr,
                                samples, &rng)});
      gsum = 0;
    } else if (!with_f0) {
      for (Sample& t : taken) t.w = k * t.w / gsum;
    }
    dvec3 c(0);
    K = with_f0 ? dvec3(0) : dvec3(k);
    for (const Sample& t : taken) {
      c += t.w * dvec3(t.r.c);
      if (with_f0) K += t.w;
      for (const EnvTerm& e : t.r.env) env.push_back({scale * t.w * e.w, e.org, e.dir});
    }
    return c;
  }

  Traced trace(const dvec3& o, const dvec3& d, double tnear, double tfar, unsigned skip, int depth, bool primary,
               const double bg[4], double weight, double tolerance, const Footprint* fp = nullptr,
               int samples = 1, Rng* rng = nullptr) const {
    Traced out;
    double T = 1.0;  // the alpha channel's
    dvec3 Tc(1.0);   // the colour channels'
    for (const Hit& h : all_hits(o, d, tnear, tfar, skip)) {
      dvec3 P, N, G;
      double alpha = 1.0, k = 0;
      dvec3 c = shade(h, o, d, fp, P, N, G, alpha);
      const Material& mat = scene.materials[scene.triangle_material[h.prim]];
      dvec3 n;
      int32_t mirror = tri_mirror[h.prim];
      if (mirror >= 0) {
        n = mirror_normal[size_t(mirror)];
        // reflecting on its front only: seen from behind, a mirror is its own colour
        k = glm::dot(d, n) < 0 ? double(scene.mirrors[size_t(mirror)].reflectivity) : 0.0;
        if (tolerance > 0 && weight * k < tolerance) k = 0;  // below the tolerance: not reflected
      } else {
        k = double(mat.reflectivity);
        n = N;
      }
      dvec3 r = d - 2.0 * glm::dot(d, n) * n;
      double rlen = glm::length(r);
      const double rough = mirror >= 0 ? double(scene.mirrors[size_t(mirror)].roughness) : double(mat.roughness);
      if (depth > 0 && k > 0 && rng && (rough > 0 || (mirror < 0 && mat.has_f0()))) {
        // a rough mirror: the GGX lobe around its plane's normal, without Fresnel, weight k
        dvec3 K(0), f0 = d3(mat.f0);
        dvec3 refl = mirror >= 0 ? glossy(rough, nullptr, k, P, n, G, d, h.prim, depth, bg, weight * k, tolerance,
                                          samples, *rng, Tc * alpha, out.env, K)
                                 : glossy(rough, mat.has_f0() ? &f0 : nullptr, k, P, N, G, d, h.prim, depth, bg,
                                          weight, tolerance, samples, *rng, Tc * alpha, out.env, K);
        c = refl + (1.0 - K) * c;
      } else if (depth > 0 && k > 0 && rlen > 0) {
        r /= rlen;
        double scale = std::max({1.0, std::abs(P.x), std::abs(P.y), std::abs(P.z)});
        dvec3 q = P + (1e-6 * scale) * G;  // off the surface, on the side the ray came from
        Traced refl = trace(q, r, 0.0, std::numeric_limits<double>::infinity(), h.prim, depth - 1, false, bg,
                            mirror >= 0 ? weight * k : weight, tolerance, nullptr, samples, rng);
        c = k * dvec3(refl.c) + (1.0 - k) * c;
        for (const EnvTerm& e : refl.env) out.env.push_back({Tc * alpha * k * e.w, e.org, e.dir});
      }
      out.c += glm::dvec4(Tc * alpha * c, T * alpha);
      T *= 1.0 - alpha;
      Tc *= (1.0 - alpha) * dvec3(double(mat.transmittance.x), double(mat.transmittance.y),
                                  double(mat.transmittance.z));
      if (!(T > 0)) return out;
    }
    if (!primary && scene.environment.present)
      out.env.push_back({Tc * double(scene.environment.intensity), o, d});
    else
      out.c += glm::dvec4(Tc.x * bg[0], Tc.y * bg[1], Tc.z * bg[2], T * bg[3]);
    return out;
  }
};

RayTracer::RayTracer(const Scene& scene, EnvironmentSampler env_sampler) : impl_(std::make_unique<Impl>()) {
  auto t0 = std::chrono::steady_clock::now();
  Impl& I = *impl_;
  I.scene = scene;
  I.env_sampler = std::move(env_sampler);
  const Scene& s = I.scene;
  if (s.environment.present && s.environment.box && !s.environment.dynamic) {
    I.env_box = true;
    I.box = environment_box(s.environment, {}, s.source);
  }
  uint32_t n = s.triangle_count();
  I.textures = build_texture_pool(s.textures);
  if (s.positions.size() != size_t(n) * 3 || s.normals.size() != size_t(n) * 3)
    throw Error(s.source + ": scene has " + std::to_string(n) + " triangles but " + std::to_string(s.positions.size()) +
                " positions and " + std::to_string(s.normals.size()) + " normals (want 3 per triangle)");
  for (uint32_t t = 0; t < n; ++t)
    if (s.triangle_material[t] >= s.materials.size())
      throw Error(s.source + ": triangle " + std::to_string(t) + " has no material " +
                  std::to_string(s.triangle_material[t]));
  I.key_id = strata::key_ids(s);
  I.tri_mirror.assign(n, -1);
  for (size_t m = 0; m < s.mirrors.size(); ++m) {
    const Mirror& mr = s.mirrors[m];
    if (mr.object >= s.objects.size())
      throw Error(s.source + ": mirror " + std::to_string(m) + " names no object " + std::to_string(mr.object));
    const Object& o = s.objects[mr.object];
    for (uint32_t t = o.first_triangle; t < o.first_triangle + o.triangle_count && t < n; ++t)
      I.tri_mirror[t] = int32_t(m);
    dvec3 nn = d3(mr.normal);
    double len = glm::length(nn);
    I.mirror_normal.push_back(len > 0 ? nn / len : dvec3(0, 1, 0));
  }

  I.device = rtcNewDevice("verbose=0");
  if (!I.device)
    throw Error(s.source + ": ray tracer: rtcNewDevice failed (Embree error " +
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
    for (uint32_t t = 0; t < n; ++t) {
      size_t b = 3 * size_t(t);
      // a triangle with a non-finite vertex is never hit (the rasterizer rejects it as `nan`)
      bool ok = finite(s.positions[b]) && finite(s.positions[b + 1]) && finite(s.positions[b + 2]);
      for (size_t k = 0; k < 3; ++k) {
        const Vec3 p = ok ? s.positions[b + k] : Vec3{};
        vb[3 * (b + k)] = p.x;
        vb[3 * (b + k) + 1] = p.y;
        vb[3 * (b + k) + 2] = p.z;
        ib[b + k] = unsigned(b + k);
      }
    }
    rtcSetGeometryIntersectFilterFunction(g, &skip_filter);
    rtcCommitGeometry(g);
    rtcAttachGeometryByID(I.bvh, g, 0);
    rtcReleaseGeometry(g);
  }
  rtcCommitScene(I.bvh);
  I.check("BVH build");
  I.build_ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
}

RayTracer::~RayTracer() = default;

double RayTracer::build_ms() const { return impl_->build_ms; }

Image RayTracer::render(const Camera& camera, int width, int height, const RaytraceOptions& options,
                        const EnvironmentSampler& env_sampler) const {
  const Impl& I = *impl_;
  if (width < 1 || height < 1 || width > ST_MAX_IMAGE_SIDE || height > ST_MAX_IMAGE_SIDE)
    throw Error("image size " + std::to_string(width) + "x" + std::to_string(height) + " is outside 1.." +
                std::to_string(ST_MAX_IMAGE_SIDE));
  if (options.max_depth < 0) throw Error("ray tracer: max_depth must be >= 0, not " + std::to_string(options.max_depth));
  // the rasterizer's camera (docs/rasterization.md §1), in double, inverted
  dvec3 eye = d3(camera.eye);
  glm::dmat4 vp = glm::perspective(glm::radians(double(camera.fov_y_deg)), double(width) / double(height),
                                   double(camera.near), double(camera.far)) *
                  glm::lookAt(eye, d3(camera.target), d3(camera.up));
  glm::dmat4 inv = glm::inverse(vp);
  const Vec4& bgc = I.scene.background;
  const double bg[4] = {double(bgc.x) * bgc.w, double(bgc.y) * bgc.w, double(bgc.z) * bgc.w, double(bgc.w)};

  Image img{width, height, std::vector<float>(size_t(width) * size_t(height) * 4, 0.0f)};
  // the environment terms of every pixel, per row (rows are traced by several threads)
  struct PixelTerm {
    size_t pixel;
    Vec3 w;  // per colour channel
    Vec3 dir;
  };
  // rows are traced in bands, each band's environment terms sampled before the next (glossy
  // reflection makes hundreds of terms a pixel)
  const int band = 16;
  int band_y0 = 0;
  std::vector<std::vector<PixelTerm>> row_terms(static_cast<size_t>(band));
  auto render_row = [&](int y) {
    double ny = 1.0 - 2.0 * (double(y) + 0.5 + options.sample_y) / double(height);
    // the direction of the eye ray through image point (px, py), in pixels
    auto direction = [&](double px, double py) {
      double nx = 2.0 * px / double(width) - 1.0, nyy = 1.0 - 2.0 * py / double(height);
      glm::dvec4 pf = inv * glm::dvec4(nx, nyy, 1.0, 1.0);
      return glm::normalize(dvec3(pf) / pf.w - eye);
    };
    for (int x = 0; x < width; ++x) {
      double nx = 2.0 * (double(x) + 0.5 + options.sample_x) / double(width) - 1.0;
      glm::dvec4 pn = inv * glm::dvec4(nx, ny, -1.0, 1.0), pf = inv * glm::dvec4(nx, ny, 1.0, 1.0);
      dvec3 nearp = dvec3(pn) / pn.w, farp = dvec3(pf) / pf.w;
      dvec3 d = glm::normalize(farp - eye);
      const double cx = double(x) + 0.5 + options.sample_x, cy = double(y) + 0.5 + options.sample_y, eps = 1.0 / 64;
      const Impl::Footprint fp{direction(cx - eps, cy), direction(cx + eps, cy), direction(cx, cy - eps),
                               direction(cx, cy + eps), eps};
      // between the near and the far plane, what the rasterizer's clipping keeps
      double tnear = std::max(0.0, glm::dot(nearp - eye, d)), tfar = glm::dot(farp - eye, d);
      size_t p = size_t(y) * size_t(width) + size_t(x);
      Rng rng{options.seed * 0xD1B54A32D192ED03ull + uint64_t(p) + 1};
      Impl::Traced tr = I.trace(eye, d, tnear, tfar, ~0u, options.max_depth, true, bg, 1.0, options.tolerance, &fp,
                                options.glossy_samples, &rng);
      float* px = &img.rgba[p * 4];
      for (int c = 0; c < 4; ++c) px[c] = float(tr.c[c]);
      for (const Impl::EnvTerm& e : tr.env) {
        dvec3 look = I.env_box ? box_direction(I.box, e.org, e.dir) : e.dir;
        row_terms[size_t(y - band_y0)].push_back(
            {p, {float(e.w.x), float(e.w.y), float(e.w.z)}, {float(look.x), float(look.y), float(look.z)}});
      }
    }
  };

  int threads = options.threads > 0 ? options.threads : int(std::max(1u, std::thread::hardware_concurrency()));
  threads = std::min(threads, height);
  const EnvironmentSampler& sampler = env_sampler ? env_sampler : I.env_sampler;
  if (I.scene.environment.present && !sampler)
    throw Error("ray tracer: the scene has an environment but no sampler was given");
  for (band_y0 = 0; band_y0 < height; band_y0 += band) {
    const int band_y1 = std::min(height, band_y0 + band);
    std::atomic<int> next{band_y0};
    auto worker = [&] {
      for (int y = next.fetch_add(1); y < band_y1; y = next.fetch_add(1)) render_row(y);
    };
    std::vector<std::thread> pool;
    for (int i = 1; i < std::min(threads, band_y1 - band_y0); ++i) pool.emplace_back(worker);
    worker();
    for (std::thread& t : pool) t.join();
    I.check("render");
    if (I.scene.environment.present) {
      std::vector<Vec3> dirs;
      for (const auto& row : row_terms)
        for (const PixelTerm& t : row) dirs.push_back(t.dir);
      std::vector<Vec4> e = dirs.empty() ? std::vector<Vec4>{} : sampler(dirs);
      size_t i = 0;
      for (const auto& row : row_terms)  // in pixel order: the sums do not depend on the threads
        for (const PixelTerm& t : row) {
          float* px = &img.rgba[t.pixel * 4];
          px[0] += t.w.x * e[i].x;
          px[1] += t.w.y * e[i].y;
          px[2] += t.w.z * e[i].z;
          ++i;
        }
    }
    for (auto& row : row_terms) row.clear();
  }
  return img;
}

}  // namespace strata::detail
