// strata — environment maps: loaders (through read_image, i.e. OpenImageIO), cross-layout
// unpacking, and the host side of kernels/envmap.cl.
#include "environment_map.hpp"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>
#include <sstream>

#include "context_access.hpp"
#include "runtime.hpp"
#include "strata/error.hpp"
#include "shared.h"

namespace strata {

const char* kind_name(EnvironmentMap::Kind kind) {
  switch (kind) {
    case EnvironmentMap::LatLong: return "lat-long";
    case EnvironmentMap::Cube: return "cube";
    case EnvironmentMap::Sphere: return "sphere";
  }
  return "unknown";
}

void validate(const EnvironmentMap& map, const std::string& what) {
  if (map.kind != EnvironmentMap::LatLong && map.kind != EnvironmentMap::Cube && map.kind != EnvironmentMap::Sphere)
    throw Error(what + ": unknown environment map kind " + std::to_string(int(map.kind)));
  if (map.width <= 0 || map.height <= 0 || map.width > detail::kMaxEnvironmentSide ||
      map.height > detail::kMaxEnvironmentSide)
    throw Error(what + ": " + kind_name(map.kind) + " map size " + std::to_string(map.width) + "x" +
                std::to_string(map.height) + " is outside 1.." + std::to_string(detail::kMaxEnvironmentSide));
  if (map.kind == EnvironmentMap::Cube && map.width != map.height)
    throw Error(what + ": cube faces must be square, not " + std::to_string(map.width) + "x" + std::to_string(map.height));
  if (map.rgba.size() != map.texel_count() * 4)
    throw Error(what + ": " + kind_name(map.kind) + " map holds " + std::to_string(map.rgba.size()) +
                " floats, its size needs " + std::to_string(map.texel_count() * 4));
}

}  // namespace strata

namespace strata::detail {

namespace {

std::string size_text(const Image& im) { return std::to_string(im.width) + "x" + std::to_string(im.height); }

// Copies the n×n square at (x0, y0) of `src` into face `face` of `cube`, rotated by 180° if asked.
void copy_face(const Image& src, int x0, int y0, int n, bool rotate180, EnvironmentMap& cube, int face) {
  for (int j = 0; j < n; ++j)
    for (int i = 0; i < n; ++i) {
      int si = rotate180 ? n - 1 - i : i, sj = rotate180 ? n - 1 - j : j;
      const float* from = &src.rgba[(size_t(y0 + sj) * size_t(src.width) + size_t(x0 + si)) * 4];
      float* to = &cube.rgba[((size_t(face) * size_t(n) + size_t(j)) * size_t(n) + size_t(i)) * 4];
      std::memcpy(to, from, 4 * sizeof(float));
    }
}

void check_side(int side, const std::string& what) {
  if (side > kMaxEnvironmentSide)
    throw Error(what + ": environment map side " + std::to_string(side) + " exceeds " +
                std::to_string(kMaxEnvironmentSide));
}

// A single-image map (lat-long or sphere) taking the image's texels as they are.
EnvironmentMap map_from_image(EnvironmentMap::Kind kind, Image image, const std::string& what) {
  check_side(std::max(image.width, image.height), what);
  EnvironmentMap m;
  m.kind = kind;
  m.width = image.width;
  m.height = image.height;
  m.rgba = std::move(image.rgba);
  validate(m, what);
  return m;
}

// The sphere map's bilinear sample at (u, v), in double (env_sphere_bilinear).
std::array<double, 4> sphere_bilinear(const EnvironmentMap& m, double u, double v) {
  double x = u * m.width - 0.5, y = (1.0 - v) * m.height - 0.5;
  double fx = std::floor(x), fy = std::floor(y), ax = x - fx, ay = y - fy;
  int x0 = int(fx), y0 = int(fy);
  int x1 = std::clamp(x0 + 1, 0, m.width - 1), y1 = std::clamp(y0 + 1, 0, m.height - 1);
  x0 = std::clamp(x0, 0, m.width - 1);
  y0 = std::clamp(y0, 0, m.height - 1);
  auto at = [&](int i, int j, int c) { return double(m.rgba[(size_t(j) * size_t(m.width) + size_t(i)) * 4 + size_t(c)]); };
  std::array<double, 4> out{};
  for (int c = 0; c < 4; ++c)
    out[size_t(c)] = (at(x0, y0, c) * (1 - ax) + at(x1, y0, c) * ax) * (1 - ay) +
                     (at(x0, y1, c) * (1 - ax) + at(x1, y1, c) * ax) * ay;
  return out;
}

// A sphere map's texels outside the unit disc hold its rim colour, the value at −z, which
// kernels/envmap.cl reads from texel (0, 0). An image does not carry it (a photographed ball shows
// the backdrop there), so it is estimated from the texels inside: the means m1, m2 of 4·N bilinear
// samples on the circles 1.5 and 3 texels inside the rim (the circles env_sample_sphere
// interpolates from, every tap inside the disc), at angles t1, t2 from −z. Around −z the mean over
// a circle is even in the angle, m(t) = f0 + c·t² + O(t⁴), so f0 = (m1·t2² − m2·t1²)/(t2² − t1²)
// (Richardson's extrapolation; the plain mean m1 would keep the curvature term c·t1²). Channels
// are kept ≥ 0 (an extrapolation from a backdrop-tinged rim could go below). Maps under 8 texels,
// which the lookups sample bilinearly up to the rim, keep their texels.
void fill_outside_disc(EnvironmentMap& m) {
  int n = std::min(m.width, m.height);
  if (n < 8) return;
  const double kPi = 3.14159265358979323846;
  auto circle_mean = [&](double rho) {
    std::array<double, 4> mean{};
    const int samples = 4 * n;
    for (int k = 0; k < samples; ++k) {
      double phi = k * (2 * kPi / samples);
      std::array<double, 4> s = sphere_bilinear(m, 0.5 + rho * std::cos(phi), 0.5 + rho * std::sin(phi));
      for (int c = 0; c < 4; ++c) mean[size_t(c)] += s[size_t(c)] / samples;
    }
    return mean;
  };
  double rho1 = 0.5 - 1.5 / n, rho2 = 0.5 - 3.0 / n;
  double t1 = 2 * std::acos(2 * rho1), t2 = 2 * std::acos(2 * rho2);
  std::array<double, 4> m1 = circle_mean(rho1), m2 = circle_mean(rho2), rim{};
  for (int c = 0; c < 4; ++c)
    rim[size_t(c)] = std::max(0.0, (m1[size_t(c)] * t2 * t2 - m2[size_t(c)] * t1 * t1) / (t2 * t2 - t1 * t1));
  for (int j = 0; j < m.height; ++j)
    for (int i = 0; i < m.width; ++i) {
      double a = 2 * (i + 0.5) / m.width - 1, b = 1 - 2 * (j + 0.5) / m.height;
      if (a * a + b * b <= 1) continue;
      for (int c = 0; c < 4; ++c) m.rgba[(size_t(j) * size_t(m.width) + size_t(i)) * 4 + size_t(c)] = float(rim[size_t(c)]);
    }
}

}  // namespace

EnvironmentMap latlong_from_image(Image image, const std::string& what) {
  if (image.width <= 0 || image.height <= 0) throw Error(what + ": empty lat-long image");
  return map_from_image(EnvironmentMap::LatLong, std::move(image), what);
}

EnvironmentMap sphere_from_image(Image image, const std::string& what) {
  if (image.width <= 0 || image.width != image.height)
    throw Error(what + ": a sphere map must be a square image, not " + size_text(image));
  EnvironmentMap m = map_from_image(EnvironmentMap::Sphere, std::move(image), what);
  fill_outside_disc(m);
  return m;
}

EnvironmentMap cube_from_faces(const std::array<Image, 6>& faces, const std::array<std::string, 6>& what) {
  static const char* kFace[6] = {"+x", "-x", "+y", "-y", "+z", "-z"};
  int n = faces[0].width;
  for (int f = 0; f < 6; ++f) {
    const Image& im = faces[size_t(f)];
    if (im.width <= 0 || im.width != im.height)
      throw Error(what[size_t(f)] + ": cube face " + kFace[f] + " must be square, not " + size_text(im));
    if (im.width != n)
      throw Error(what[size_t(f)] + ": cube face " + kFace[f] + " is " + size_text(im) + ", face +x (" + what[0] +
                  ") is " + size_text(faces[0]));
  }
  check_side(n, what[0]);
  EnvironmentMap m;
  m.kind = EnvironmentMap::Cube;
  m.width = m.height = n;
  m.rgba.resize(size_t(n) * size_t(n) * 6 * 4);
  for (int f = 0; f < 6; ++f) copy_face(faces[size_t(f)], 0, 0, n, false, m, f);
  return m;
}

EnvironmentMap cube_from_cross(const Image& cross, const std::string& what) {
  // Cells (column, row) of the faces +x, -x, +y, -y, +z, -z.
  static const int kHorizontal[6][2] = {{2, 1}, {0, 1}, {1, 0}, {1, 2}, {1, 1}, {3, 1}};
  static const int kVertical[6][2] = {{2, 1}, {0, 1}, {1, 0}, {1, 2}, {1, 1}, {1, 3}};
  bool horizontal = cross.width > 0 && cross.width % 4 == 0 && cross.height * 4 == cross.width * 3;
  bool vertical = cross.width > 0 && cross.width % 3 == 0 && cross.height * 3 == cross.width * 4;
  if (!horizontal && !vertical)
    throw Error(what + ": a cube-map cross must be 4:3 (horizontal) or 3:4 (vertical) with square faces, not " +
                size_text(cross));
  int n = horizontal ? cross.width / 4 : cross.width / 3;
  check_side(n, what);
  EnvironmentMap m;
  m.kind = EnvironmentMap::Cube;
  m.width = m.height = n;
  m.rgba.resize(size_t(n) * size_t(n) * 6 * 4);
  const int(*cells)[2] = horizontal ? kHorizontal : kVertical;
  for (int f = 0; f < 6; ++f)
    copy_face(cross, cells[f][0] * n, cells[f][1] * n, n, vertical && f == 5, m, f);
  return m;
}

namespace {

// The buffers of these one-off conversions and lookups live for one call; the ray tracer's
// environment (DeviceEnvironment) keeps its texels.
cl::Buffer scratch(Runtime& rt, size_t bytes, const char* what) {
  cl_int err = CL_SUCCESS;
  cl::Buffer b(rt.context(), CL_MEM_READ_WRITE, std::max<size_t>(bytes, 16), nullptr, &err);
  cl_check(err, (std::string("clCreateBuffer(") + what + ")").c_str());
  return b;
}

cl::Buffer upload(Runtime& rt, const char* what, const void* data, size_t bytes) {
  cl::Buffer b = scratch(rt, bytes, what);
  if (bytes) STRATA_CL_CHECK(rt.queue().enqueueWriteBuffer(b, CL_TRUE, 0, bytes, data));
  return b;
}

void download(Runtime& rt, cl::Buffer& b, void* data, size_t bytes) {
  if (bytes) STRATA_CL_CHECK(rt.queue().enqueueReadBuffer(b, CL_TRUE, 0, bytes, data));
}

}  // namespace

std::vector<float> device_texels(const EnvironmentMap& map) {
  std::vector<float> out = map.rgba;
  if (map.kind == EnvironmentMap::LatLong) {
    for (int row : {0, map.height - 1}) {
      double sum[4] = {0, 0, 0, 0};
      for (int i = 0; i < map.width; ++i)
        for (int c = 0; c < 4; ++c) sum[c] += map.rgba[(size_t(row) * size_t(map.width) + size_t(i)) * 4 + size_t(c)];
      for (int c = 0; c < 4; ++c) out.push_back(float(sum[c] / map.width));
    }
  }
  return out;
}

namespace {

cl::Buffer upload_map(Runtime& rt, const char* name, const EnvironmentMap& map) {
  std::vector<float> texels = device_texels(map);
  return upload(rt, name, texels.data(), texels.size() * sizeof(float));
}

std::vector<float> pack_directions(const std::vector<Vec3>& dirs) {
  std::vector<float> out(dirs.size() * 4, 0.0f);
  for (size_t i = 0; i < dirs.size(); ++i) {
    out[i * 4 + 0] = dirs[i].x;
    out[i * 4 + 1] = dirs[i].y;
    out[i * 4 + 2] = dirs[i].z;
  }
  return out;
}

int checked_count(size_t n, const char* what) {
  if (n > size_t(1) << 28) throw Error(std::string(what) + ": too many queries (" + std::to_string(n) + ")");
  return int(n);
}

}  // namespace

EnvironmentMap convert_environment(Runtime& rt, const EnvironmentMap& source, EnvironmentMap::Kind kind, int width,
                                   int height) {
  validate(source, "environment map conversion source");
  EnvironmentMap out;
  out.kind = kind;
  out.width = width;
  out.height = kind == EnvironmentMap::Cube ? width : height;
  if (out.width <= 0 || out.height <= 0 || out.width > kMaxEnvironmentSide || out.height > kMaxEnvironmentSide)
    throw Error(std::string("environment map conversion: target ") + kind_name(kind) + " size " +
                std::to_string(width) + "x" + std::to_string(height) + " is outside 1.." +
                std::to_string(kMaxEnvironmentSide));
  size_t texels = out.texel_count();
  if (texels > size_t(1) << 28) throw Error("environment map conversion: target is too large");
  out.rgba.resize(texels * 4);
  cl::Buffer src = upload_map(rt, "environment texels", source);
  cl::Buffer dst = scratch(rt, out.rgba.size() * sizeof(float), "environment lookups");
  cl::Kernel k = rt.kernel("envmap_resample");
  set_args(k, cl_int(source.kind), src, cl_int(source.width), cl_int(source.height), cl_int(kind), cl_int(out.width),
           cl_int(out.height), cl_int(texels), dst);
  rt.launch("envmap.resample", k, texels, 64);
  download(rt, dst, out.rgba.data(), out.rgba.size() * sizeof(float));
  return out;
}

std::vector<Vec4> sample_environment(Runtime& rt, const EnvironmentMap& map, const std::vector<Vec3>& directions) {
  validate(map);
  int count = checked_count(directions.size(), "sample_environment");
  std::vector<Vec4> out(directions.size());
  if (count == 0) return out;
  std::vector<float> d = pack_directions(directions);
  cl::Buffer data = upload_map(rt, "environment texels", map);
  cl::Buffer dirs = upload(rt, "environment queries", d.data(), d.size() * sizeof(float));
  cl::Buffer res = scratch(rt, out.size() * sizeof(Vec4), "environment lookups");
  cl::Kernel k = rt.kernel("envmap_sample");
  set_args(k, cl_int(map.kind), data, cl_int(map.width), cl_int(map.height), cl_int(count), dirs, res);
  rt.launch("envmap.sample", k, size_t(count), 64);
  download(rt, res, out.data(), out.size() * sizeof(Vec4));
  return out;
}

Vec3 capture_point(const Environment& env, const Vec3& dynamic_centre) {
  if (env.capture_set) return env.capture;
  if (env.dynamic) return dynamic_centre;
  return {0.5f * (env.box_min.x + env.box_max.x), 0.5f * (env.box_min.y + env.box_max.y),
          0.5f * (env.box_min.z + env.box_max.z)};
}

EnvironmentBox environment_box(const Environment& env, const Vec3& dynamic_centre, const std::string& what) {
  EnvironmentBox b{env.box_min, env.box_max, capture_point(env, dynamic_centre)};
  auto text = [](const Vec3& v) {
    std::ostringstream o;
    o << "[" << v.x << ", " << v.y << ", " << v.z << "]";
    return o.str();
  };
  const float lo[3] = {b.min.x, b.min.y, b.min.z}, hi[3] = {b.max.x, b.max.y, b.max.z};
  const float c[3] = {b.capture.x, b.capture.y, b.capture.z};
  for (int a = 0; a < 3; ++a) {
    if (!std::isfinite(lo[a]) || !std::isfinite(hi[a]) || !(lo[a] < hi[a]))
      throw Error(what + ": environment box min " + text(b.min) + " must be below max " + text(b.max) +
                  " on every axis");
    if (!(c[a] > lo[a] && c[a] < hi[a]))
      throw Error(what + ": environment capture point " + text(b.capture) + " is not inside the box " +
                  text(b.min) + " .. " + text(b.max));
  }
  return b;
}

std::vector<float> box_record(const EnvironmentBox& b) {
  return {b.min.x, b.min.y, b.min.z, 0.0f, b.max.x, b.max.y, b.max.z, 0.0f, b.capture.x, b.capture.y, b.capture.z, 0.0f};
}

glm::dvec3 box_direction(const EnvironmentBox& b, const glm::dvec3& p, const glm::dvec3& r) {
  const glm::dvec3 lo(b.min.x, b.min.y, b.min.z), hi(b.max.x, b.max.y, b.max.z);
  double t_entry = 0.0, t_exit = std::numeric_limits<double>::infinity();
  for (int a = 0; a < 3; ++a) {
    if (r[a] == 0.0) {  // parallel to the slab: inside it throughout, or never
      if (!(p[a] >= lo[a] && p[a] <= hi[a])) return r;
      continue;
    }
    double t0 = (lo[a] - p[a]) / r[a], t1 = (hi[a] - p[a]) / r[a];
    t_entry = std::max(t_entry, std::min(t0, t1));
    t_exit = std::min(t_exit, std::max(t0, t1));
  }
  if (!(t_exit >= t_entry) || !std::isfinite(t_exit)) return r;
  return (p + t_exit * r) - glm::dvec3(b.capture.x, b.capture.y, b.capture.z);
}

std::vector<Vec4> sample_environment_box(Runtime& rt, const EnvironmentMap& map, const EnvironmentBox& box,
                                         const std::vector<Vec3>& points, const std::vector<Vec3>& dirs,
                                         std::vector<Vec3>* looked_up) {
  validate(map);
  if (points.size() != dirs.size())
    throw Error("sample_environment_box: " + std::to_string(points.size()) + " points but " +
                std::to_string(dirs.size()) + " directions");
  int count = checked_count(dirs.size(), "sample_environment_box");
  std::vector<Vec4> out(dirs.size()), used(dirs.size());
  if (count == 0) return out;
  std::vector<float> texels = device_texels(map), rec = box_record(box);
  texels.insert(texels.end(), rec.begin(), rec.end());
  std::vector<float> pp = pack_directions(points), dd = pack_directions(dirs);
  cl::Buffer data = upload(rt, "environment texels", texels.data(), texels.size() * sizeof(float));
  cl::Buffer pb = upload(rt, "environment points", pp.data(), pp.size() * sizeof(float));
  cl::Buffer db = upload(rt, "environment queries", dd.data(), dd.size() * sizeof(float));
  cl::Buffer res = scratch(rt, out.size() * sizeof(Vec4), "environment lookups");
  cl::Buffer res_dir = scratch(rt, out.size() * sizeof(Vec4), "environment lookups");
  cl::Kernel k = rt.kernel("envmap_sample_box");
  set_args(k, cl_int(map.kind), data, cl_int(map.width), cl_int(map.height), cl_int(count), pb, db, res, res_dir);
  rt.launch("envmap.sample_box", k, size_t(count), 64);
  download(rt, res, out.data(), out.size() * sizeof(Vec4));
  download(rt, res_dir, used.data(), used.size() * sizeof(Vec4));
  if (looked_up) {
    looked_up->clear();
    for (const Vec4& u : used) looked_up->push_back({u.x, u.y, u.z});
  }
  return out;
}

DeviceEnvironment::DeviceEnvironment(Runtime& rt, const EnvironmentMap& map)
    : rt_(rt), kind_(map.kind), width_(map.width), height_(map.height) {
  validate(map);
  std::vector<float> texels = device_texels(map);
  cl_int err = CL_SUCCESS;
  texels_ = cl::Buffer(rt.context(), CL_MEM_READ_ONLY, texels.size() * sizeof(float), nullptr, &err);
  cl_check(err, "clCreateBuffer(environment map)");
  rt.write(texels_, 0, texels.size() * sizeof(float), texels.data(), "environment map");
}

std::vector<Vec4> DeviceEnvironment::sample(const std::vector<Vec3>& directions) {
  int count = checked_count(directions.size(), "environment samples");
  std::vector<Vec4> out(directions.size());
  if (count == 0) return out;
  std::vector<float> d = pack_directions(directions);
  cl::Buffer dirs = scratch(rt_, d.size() * sizeof(float), "environment lookups");
  rt_.write(dirs, 0, d.size() * sizeof(float), d.data(), "environment queries");
  cl::Buffer res = scratch(rt_, out.size() * sizeof(Vec4), "environment lookups");
  cl::Kernel k = rt_.kernel("envmap_sample");
  set_args(k, cl_int(kind_), texels_, cl_int(width_), cl_int(height_), cl_int(count), dirs, res);
  rt_.launch("envmap.sample", k, size_t(count), 64);
  download(rt_, res, out.data(), out.size() * sizeof(Vec4));
  return out;
}

std::vector<Vec4> environment_address(Runtime& rt, EnvironmentMap::Kind kind, int width, int height,
                                      const std::vector<Vec3>& directions) {
  int count = checked_count(directions.size(), "environment_address");
  std::vector<Vec4> out(directions.size());
  if (count == 0) return out;
  std::vector<float> d = pack_directions(directions);
  cl::Buffer dirs = upload(rt, "environment queries", d.data(), d.size() * sizeof(float));
  cl::Buffer res = scratch(rt, out.size() * sizeof(Vec4), "environment lookups");
  cl::Kernel k = rt.kernel("envmap_address");
  set_args(k, cl_int(kind), cl_int(width), cl_int(height), cl_int(count), dirs, res);
  rt.launch("envmap.address", k, size_t(count), 64);
  download(rt, res, out.data(), out.size() * sizeof(Vec4));
  return out;
}

std::vector<Vec4> environment_direction(Runtime& rt, EnvironmentMap::Kind kind, const std::vector<Vec4>& coords) {
  int count = checked_count(coords.size(), "environment_direction");
  std::vector<Vec4> out(coords.size());
  if (count == 0) return out;
  cl::Buffer in = upload(rt, "environment queries", coords.data(), coords.size() * sizeof(Vec4));
  cl::Buffer res = scratch(rt, out.size() * sizeof(Vec4), "environment lookups");
  cl::Kernel k = rt.kernel("envmap_direction");
  set_args(k, cl_int(kind), cl_int(count), in, res);
  rt.launch("envmap.direction", k, size_t(count), 64);
  download(rt, res, out.data(), out.size() * sizeof(Vec4));
  return out;
}


// --- glossy reflection ---------------------------------------------------------------------------

double radical_inverse(uint32_t i) {
  uint32_t b = i;
  b = (b << 16) | (b >> 16);
  b = ((b & 0x55555555u) << 1) | ((b & 0xAAAAAAAAu) >> 1);
  b = ((b & 0x33333333u) << 2) | ((b & 0xCCCCCCCCu) >> 2);
  b = ((b & 0x0F0F0F0Fu) << 4) | ((b & 0xF0F0F0F0u) >> 4);
  b = ((b & 0x00FF00FFu) << 8) | ((b & 0xFF00FF00u) >> 8);
  return double(b) * 2.3283064365386963e-10;
}

namespace {

// Texel count of a map's level 0, for the solid angle a texel spans (a sphere map's disc only).
int solid_angle_texels(const EnvironmentMap& m) {
  if (m.kind == EnvironmentMap::Cube) return 6 * m.width * m.width;
  if (m.kind == EnvironmentMap::Sphere) return std::max(1, int(double(m.width) * m.height * 0.785398163));
  return m.width * m.height;
}

// The source's box-filtered mip chain, as envmap_prefilter reads it: every level's device
// texels in one buffer and (offset, width, height) per level. Each level halves the last
// (bilinear samples at the halved map's texel centres are the 2 × 2 box average).
struct MipChain {
  cl::Buffer texels, table;
  int count = 0;
};

MipChain mip_chain(Runtime& rt, const EnvironmentMap& map) {
  std::vector<float> all;
  std::vector<int32_t> table;
  EnvironmentMap level = map;
  for (;;) {
    std::vector<float> t = device_texels(level);
    table.insert(table.end(), {int32_t(all.size()), level.width, level.height});
    all.insert(all.end(), t.begin(), t.end());
    int w = level.width / 2, h = level.kind == EnvironmentMap::Cube ? w : level.height / 2;
    if (w < 2 || h < 2) break;
    level = convert_environment(rt, level, level.kind, w, h);
  }
  MipChain c;
  c.texels = upload(rt, "environment mip chain", all.data(), all.size() * sizeof(float));
  c.table = upload(rt, "environment mip table", table.data(), table.size() * sizeof(int32_t));
  c.count = int(table.size() / 3);
  return c;
}

EnvironmentMap prefilter_with(Runtime& rt, const EnvironmentMap& map, const MipChain& mips, float roughness, int width,
                              int height, int samples) {
  EnvironmentMap out;
  out.kind = map.kind;
  out.width = width;
  out.height = map.kind == EnvironmentMap::Cube ? width : height;
  size_t texels = out.texel_count();
  out.rgba.resize(texels * 4);
  cl::Buffer dst = scratch(rt, out.rgba.size() * sizeof(float), "prefiltered environment");
  cl::Kernel k = rt.kernel("envmap_prefilter");
  set_args(k, cl_int(map.kind), mips.texels, mips.table, cl_int(mips.count), cl_int(solid_angle_texels(map)),
           cl_int(out.width), cl_int(out.height), cl_int(texels), roughness, cl_int(samples), dst);
  rt.launch("envmap.prefilter", k, texels, 64);
  download(rt, dst, out.rgba.data(), out.rgba.size() * sizeof(float));
  return out;
}

}  // namespace

double ggx_smith_g2(double nv, double nl, double alpha) {
  auto lambda = [&](double x) {
    x = std::max(x, 1e-12);
    return 0.5 * (-1.0 + std::sqrt(1.0 + alpha * alpha * (1.0 - x * x) / (x * x)));
  };
  return 1.0 / (1.0 + lambda(nv) + lambda(nl));
}

glm::dvec2 split_sum(double nv, double roughness, int samples) {
  nv = std::clamp(nv, 1e-6, 1.0);
  const double alpha = roughness * roughness, a2 = std::max(alpha * alpha, 1e-16);
  const glm::dvec3 v(std::sqrt(1.0 - nv * nv), 0.0, nv);
  double a = 0, b = 0;
  for (int i = 0; i < samples; ++i) {
    double x1 = double(i) / samples, x2 = radical_inverse(uint32_t(i));
    double ct = std::sqrt((1.0 - x1) / (1.0 + (a2 - 1.0) * x1)), st = std::sqrt(std::max(0.0, 1.0 - ct * ct));
    double phi = 2.0 * 3.14159265358979323846 * x2;
    glm::dvec3 h(st * std::cos(phi), st * std::sin(phi), ct);
    double vh = glm::dot(v, h);
    glm::dvec3 l = 2.0 * vh * h - v;
    if (!(l.z > 0) || !(vh > 0)) continue;
    double gvis = ggx_smith_g2(nv, l.z, alpha) * vh / (ct * nv);
    double fc = std::pow(1.0 - vh, 5.0);
    a += (1.0 - fc) * gvis;
    b += fc * gvis;
  }
  return {a / samples, b / samples};
}

const std::vector<float>& split_sum_table() {
  static const std::vector<float> table = [] {
    std::vector<float> t;
    t.reserve(size_t(kSplitSumSide) * kSplitSumSide * 2);
    const double last = kSplitSumSide - 1;
    for (int j = 0; j < kSplitSumSide; ++j)
      for (int i = 0; i < kSplitSumSide; ++i) {
        // roughness 0 is Schlick's F with G = 1 exactly; n·v = 0 the limit from 1e-4
        const double nv = std::max(i / last, 1e-4), fc = std::pow(1.0 - nv, 5.0);
        glm::dvec2 ab = j == 0 ? glm::dvec2(1.0 - fc, fc) : split_sum(nv, j / last);
        t.push_back(float(ab.x));
        t.push_back(float(ab.y));
      }
    return t;
  }();
  return table;
}

void glossy_level_size(const EnvironmentMap& map, int level, int& width, int& height) {
  const int face = std::max(128 >> std::min(level, 30), 8);
  if (map.kind == EnvironmentMap::Cube) {
    width = height = std::min(map.width, face);
  } else if (map.kind == EnvironmentMap::Sphere) {
    width = height = std::min(map.width, 2 * face);
  } else {
    width = std::min(map.width, 4 * face);
    height = std::max(width / 2, 1);
  }
}

EnvironmentMap prefilter_environment(Runtime& rt, const EnvironmentMap& map, float roughness, int width, int height,
                                     int samples) {
  validate(map, "environment map prefiltering source");
  if (!(roughness >= 0 && roughness <= 1)) throw Error("prefilter_environment: roughness must be in [0, 1]");
  if (samples < 1 || samples > 65536) throw Error("prefilter_environment: samples must be in 1..65536");
  if (width < 1 || height < 1 || width > kMaxEnvironmentSide || height > kMaxEnvironmentSide)
    throw Error("prefilter_environment: size " + std::to_string(width) + "x" + std::to_string(height) +
                " is outside 1.." + std::to_string(kMaxEnvironmentSide));
  MipChain mips = mip_chain(rt, map);
  return prefilter_with(rt, map, mips, roughness, width, height, samples);
}

std::vector<EnvironmentMap> prefiltered_levels(Runtime& rt, const EnvironmentMap& map) {
  validate(map, "environment map prefiltering source");
  MipChain mips = mip_chain(rt, map);
  std::vector<EnvironmentMap> levels;
  for (int j = 1; j < kGlossyLevels; ++j) {
    int w = 0, h = 0;
    glossy_level_size(map, j, w, h);
    levels.push_back(prefilter_with(rt, map, mips, float(j) / float(kGlossyLevels - 1), w, h, kPrefilterSamples));
  }
  return levels;
}

std::vector<float> glossy_block(Runtime& rt, const EnvironmentMap& map) {
  std::vector<EnvironmentMap> levels = prefiltered_levels(rt, map);
  std::vector<uint32_t> header;
  header.push_back(uint32_t(kGlossyLevels));
  header.push_back(uint32_t(kSplitSumSide));
  header.push_back(0);  // the table's offset, below
  const uint32_t header_floats = ST_GLOSSY_HEADER(uint32_t(kGlossyLevels));
  std::vector<float> body;
  for (const EnvironmentMap& l : levels) {
    header.insert(header.end(), {uint32_t(header_floats + body.size()), uint32_t(l.width), uint32_t(l.height)});
    std::vector<float> t = device_texels(l);
    body.insert(body.end(), t.begin(), t.end());
  }
  header[2] = uint32_t(header_floats + body.size());
  const std::vector<float>& table = split_sum_table();
  body.insert(body.end(), table.begin(), table.end());
  std::vector<float> out(header.size());
  for (size_t i = 0; i < header.size(); ++i) {
    uint32_t bits = header[i];
    std::memcpy(&out[i], &bits, sizeof bits);
  }
  out.insert(out.end(), body.begin(), body.end());
  return out;
}

std::vector<Vec4> sample_glossy(Runtime& rt, const EnvironmentMap& map, float roughness,
                                const std::vector<Vec3>& directions) {
  validate(map);
  int count = checked_count(directions.size(), "sample_glossy");
  std::vector<Vec4> out(directions.size());
  if (count == 0) return out;
  std::vector<float> texels = device_texels(map);
  std::vector<float> block = glossy_block(rt, map);
  texels.insert(texels.end(), block.begin(), block.end());
  cl::Buffer data = upload(rt, "environment texels", texels.data(), texels.size() * sizeof(float));
  std::vector<float> d = pack_directions(directions);
  cl::Buffer dirs = upload(rt, "environment queries", d.data(), d.size() * sizeof(float));
  cl::Buffer res = scratch(rt, out.size() * sizeof(Vec4), "environment lookups");
  cl::Kernel k = rt.kernel("envmap_glossy_sample");
  set_args(k, cl_uint(uint32_t(map.kind) | ST_ENV_GLOSSY), data, cl_int(map.width), cl_int(map.height), roughness,
           cl_int(count), dirs, res);
  rt.launch("envmap.glossy_sample", k, size_t(count), 64);
  download(rt, res, out.data(), out.size() * sizeof(Vec4));
  return out;
}

std::vector<Vec2> lookup_split_sum(Runtime& rt, const std::vector<Vec2>& nv_roughness) {
  int count = checked_count(nv_roughness.size(), "lookup_split_sum");
  std::vector<Vec2> out(nv_roughness.size());
  if (count == 0) return out;
  // a block with no levels but the first's header slots: only the table is read
  std::vector<uint32_t> header = {uint32_t(kGlossyLevels), uint32_t(kSplitSumSide), 3u};
  std::vector<float> block(3);
  std::memcpy(block.data(), header.data(), 3 * sizeof(float));
  const std::vector<float>& table = split_sum_table();
  block.insert(block.end(), table.begin(), table.end());
  cl::Buffer b = upload(rt, "split-sum table", block.data(), block.size() * sizeof(float));
  cl::Buffer q = upload(rt, "split-sum queries", nv_roughness.data(), nv_roughness.size() * sizeof(Vec2));
  cl::Buffer res = scratch(rt, out.size() * sizeof(Vec2), "split-sum lookups");
  cl::Kernel k = rt.kernel("envmap_split_sum");
  set_args(k, b, cl_int(count), q, res);
  rt.launch("envmap.split_sum", k, size_t(count), 64);
  download(rt, res, out.data(), out.size() * sizeof(Vec2));
  return out;
}

}  // namespace strata::detail

namespace strata {

EnvironmentMap load_latlong_map(const std::string& path) { return detail::latlong_from_image(read_image(path), path); }

EnvironmentMap load_sphere_map(const std::string& path) { return detail::sphere_from_image(read_image(path), path); }

EnvironmentMap load_cube_map(const std::array<std::string, 6>& face_paths) {
  std::array<Image, 6> faces;
  for (size_t f = 0; f < 6; ++f) faces[f] = read_image(face_paths[f]);
  return detail::cube_from_faces(faces, face_paths);
}

EnvironmentMap load_cube_map(const std::string& cross_path) {
  return detail::cube_from_cross(read_image(cross_path), cross_path);
}

EnvironmentMap convert_environment(Context& ctx, const EnvironmentMap& source, EnvironmentMap::Kind kind, int width,
                                   int height) {
  return detail::convert_environment(detail::runtime_of(ctx), source, kind, width, height);
}

EnvironmentMap latlong_to_cube(Context& ctx, const EnvironmentMap& latlong, int face_size) {
  if (latlong.kind != EnvironmentMap::LatLong) throw Error("latlong_to_cube: the source is not a lat-long map");
  return convert_environment(ctx, latlong, EnvironmentMap::Cube, face_size, face_size);
}

EnvironmentMap cube_to_sphere(Context& ctx, const EnvironmentMap& cube, int size) {
  if (cube.kind != EnvironmentMap::Cube) throw Error("cube_to_sphere: the source is not a cube map");
  return convert_environment(ctx, cube, EnvironmentMap::Sphere, size, size);
}

EnvironmentMap latlong_to_sphere(Context& ctx, const EnvironmentMap& latlong, int size) {
  if (latlong.kind != EnvironmentMap::LatLong) throw Error("latlong_to_sphere: the source is not a lat-long map");
  return convert_environment(ctx, latlong, EnvironmentMap::Sphere, size, size);
}

std::vector<Vec4> sample_environment(Context& ctx, const EnvironmentMap& map, const std::vector<Vec3>& directions) {
  return detail::sample_environment(detail::runtime_of(ctx), map, directions);
}

}  // namespace strata
