// strata — the scene on the device: uploads, edits, key ids, the environment map.
#include "device_scene.hpp"

#include <algorithm>
#include <chrono>
#include <cstring>

#include "environment_map.hpp"
#include "texture.hpp"
#include "validate.hpp"

namespace strata::detail {

static_assert(sizeof(StMaterial) == 80, "StMaterial must match its OpenCL C layout");
static_assert(sizeof(StLight) == 32, "StLight must match its OpenCL C layout");
static_assert(sizeof(StTexture) == 80, "StTexture must match its OpenCL C layout");

namespace {

glm::vec3 centre_of(const Scene& sc, const Object& o) {
  Vec3 c = object_centre(sc, o);
  return {c.x, c.y, c.z};
}

}  // namespace

StLight device_light(const Light& l) {
  const Vec3& v = l.type == LightType::Point ? l.position : l.direction;
  return {v.x, v.y, v.z, l.color.x, l.color.y, l.color.z,
          l.type == LightType::Point ? ST_LIGHT_POINT : ST_LIGHT_DIRECTIONAL, 0};
}

StMaterial device_material(const Material& m) {
  // an untextured alpha test is decided here, once: its alpha is 0 or 1 at every pixel
  const bool tested = m.alpha_cutoff >= 0.0f;
  float alpha = tested && m.texture < 0 ? (m.alpha >= m.alpha_cutoff ? 1.0f : 0.0f) : m.alpha;
  return {m.color.x, m.color.y, m.color.z, alpha, m.ambient, m.diffuse, m.specular, m.shininess,
          m.reflectivity, m.model == ShadingModel::Phong ? ST_MODEL_PHONG : ST_MODEL_UNLIT,
          m.texture < 0 ? ST_NONE : uint32_t(m.texture), tested ? m.alpha_cutoff : -1.0f,
          m.transmittance.x, m.transmittance.y, m.transmittance.z, 0u,
          m.roughness, m.has_f0() ? m.f0.x : -1.0f, m.has_f0() ? m.f0.y : -1.0f, m.has_f0() ? m.f0.z : -1.0f};
}

DeviceScene::DeviceScene(Runtime& rt, Scene scene) : rt_(rt), scene_(std::move(scene)) {
  const Scene& sc = scene_;
  auto t0 = std::chrono::steady_clock::now();
  validate(sc);  // the loader's validation (scene.hpp), before any device work
  static_assert(sizeof(Vec3) == 12);
  std::vector<StMaterial> mats;
  for (const Material& m : sc.materials) mats.push_back(device_material(m));
  materials_ = upload_static(mats, "materials");
  std::vector<StLight> lights;
  for (const Light& l : sc.lights) lights.push_back(device_light(l));
  lights_ = upload_static(lights, "lights");
  upload_textures();
  const uint32_t triangles = sc.triangle_count();
  triangle_mirror_.assign(triangles, ST_NONE);
  for (size_t m = 0; m < sc.mirrors.size(); ++m) {
    const Object& o = sc.objects.at(sc.mirrors[m].object);
    for (uint32_t t = o.first_triangle; t < o.first_triangle + o.triangle_count && t < triangles; ++t)
      triangle_mirror_[t] = uint32_t(m);
  }
  index_vertices();
  rank_triangles();
  use_environment(EnvmapKind::as_loaded);
  for (const Object& o : sc.objects) object_centres_.push_back(centre_of(sc, o));
  cl_check(rt.queue().finish(), "clFinish");
  upload_ms_ = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
}

void DeviceScene::upload_textures() {
  const Scene& sc = scene_;
  const size_t before = scene_bytes_;
  // texture coordinates only where a texture reads them (6 floats per triangle, (0, 0) where the
  // scene has none)
  // (in key-id order: upload_by_key; a placeholder without textures)
  const bool textured = !sc.textures.empty();  // materials may take one later (set_material)
  if (!textured) uvs_ = upload_static(std::vector<float>(4, 0.0f), "texture coordinates");
  TexturePool pool = build_texture_pool(sc.textures);
  textures_ = upload_static(pool.textures, "textures");
  texels_ = upload_static(pool.texels, "texels");
  // without textures: placeholders only
  texture_bytes_ = textured ? scene_bytes_ - before + 6 * sizeof(float) * size_t(sc.triangle_count()) : 0;
}

void DeviceScene::update_object(uint32_t object, const std::vector<Vec3>& positions, const std::vector<Vec3>& normals) {
  const Object& o = scene_.objects.at(object);
  size_t first = 3 * size_t(o.first_triangle), n = 3 * size_t(o.triangle_count);
  if (positions.size() != n || normals.size() != n)
    throw Error("internal: update_object needs 3 positions and normals per triangle", ErrorKind::Internal);
  std::copy(positions.begin(), positions.end(), scene_.positions.begin() + std::ptrdiff_t(first));
  std::copy(normals.begin(), normals.end(), scene_.normals.begin() + std::ptrdiff_t(first));
  object_centres_[object] = centre_of(scene_, o);
  index_vertices();
  rank_triangles();  // the key ids follow the positions and normals (and the device copies, in key-id order)
}

void DeviceScene::update_material(uint32_t index, const Material& m) {
  scene_.materials.at(index) = m;
  StMaterial d = device_material(m);
  rt_.write(materials_, index * sizeof(StMaterial), sizeof d, &d, "materials");
  rank_triangles();  // and the materials' parameters
}

void DeviceScene::rank_triangles() {
  auto t0 = std::chrono::steady_clock::now();
  std::vector<uint32_t> ids = strata::key_ids(scene_);
  std::vector<uint32_t> prims(ids.size());
  for (uint32_t t = 0; t < ids.size(); ++t) prims[ids[t]] = t;
  pending_rank_ms_ += std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
  const bool first_upload = !key_ids_buf_();
  key_ids_.swap(ids);  // the previous ones in ids, for the edit's rewrite
  primitive_of_key_.swap(prims);
  const size_t triangles = key_ids_.size();
  corner_stride_ = uint32_t(std::max<size_t>((triangles + 15) / 16 * 16, 16));
  if (first_upload) {
    key_ids_buf_ = upload_static(key_ids_, "key ids");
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
    rewrite(key_ids_buf_, ids, key_ids_, "key ids");
  }
  replace_static(primitive_of_key_buf_, primitive_of_key_bytes_, primitive_of_key_.data(),
                 primitive_of_key_.size() * sizeof(uint32_t), "primitives by key id");
  upload_by_key();
}

VertexTable index_vertices(const std::vector<Vec3>& corners) {
  VertexTable t;
  t.corner.resize(corners.size());
  // open addressing over a power-of-two table at most half full; slots hold vertex index + 1
  size_t slots = 16;
  while (slots < 2 * corners.size()) slots *= 2;
  std::vector<uint32_t> table(slots, 0u);
  auto bits = [](const Vec3& v, uint32_t out[3]) { std::memcpy(out, &v, sizeof(uint32_t) * 3); };
  for (size_t c = 0; c < corners.size(); ++c) {
    uint32_t b[3];
    bits(corners[c], b);
    uint64_t h = (uint64_t(b[0]) * 0x9E3779B97F4A7C15ull) ^ (uint64_t(b[1]) * 0xC2B2AE3D27D4EB4Full) ^
                 (uint64_t(b[2]) * 0x165667B19E3779F9ull);
    size_t i = size_t(h ^ (h >> 29)) & (slots - 1);
    for (;; i = (i + 1) & (slots - 1)) {
      if (table[i] == 0) {
        t.vertices.push_back(corners[c]);
        table[i] = uint32_t(t.vertices.size());
        break;
      }
      uint32_t o[3];
      bits(t.vertices[table[i] - 1], o);
      if (o[0] == b[0] && o[1] == b[1] && o[2] == b[2]) break;
    }
    t.corner[c] = table[i] - 1;
  }
  return t;
}

void DeviceScene::index_vertices() {
  auto t0 = std::chrono::steady_clock::now();
  VertexTable t = detail::index_vertices(scene_.positions);
  pending_rank_ms_ += std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
  distinct_vertices_ = std::move(t.vertices);
  corner_vertex_ = std::move(t.corner);
}

void DeviceScene::upload_by_key() {
  const Scene& sc = scene_;
  const size_t triangles = primitive_of_key_.size();
  const bool uvs = !sc.textures.empty();
  std::vector<uint32_t> c(4 * size_t(corner_stride_), 0u), material(triangles), mirror(triangles);
  std::vector<Vec3> positions(3 * triangles), normals(3 * triangles);
  std::vector<Vec2> uv(uvs ? 3 * triangles : 0, Vec2{0.0f, 0.0f});
  // The vertex table numbered in key-id order of first use: setup reads the vertices of
  // consecutive key ids (near each other in space, docs/rasterization.md §6) from nearby table
  // entries, where the scene's own vertex order would scatter them over the table.
  constexpr uint32_t unnumbered = ~0u;
  std::vector<uint32_t> number(distinct_vertices_.size(), unnumbered);
  uint32_t next = 0;
  for (size_t key = 0; key < triangles; ++key) {
    const size_t prim = primitive_of_key_[key];
    for (size_t k = 0; k < 3; ++k) {
      uint32_t& v = number[corner_vertex_[3 * prim + k]];
      if (v == unnumbered) v = next++;
      c[4 * key + k] = v;
      positions[3 * key + k] = sc.positions[3 * prim + k];
      normals[3 * key + k] = sc.normals[3 * prim + k];
      if (uvs && !sc.uvs.empty()) uv[3 * key + k] = sc.uvs[3 * prim + k];
    }
    c[4 * key + 3] = uint32_t(prim);
    material[key] = sc.triangle_material[prim];
    mirror[key] = triangle_mirror_[prim];
  }
  vertex_count_ = next;  // every distinct vertex is a corner of some triangle
  vertex_stride_ = uint32_t(std::max<size_t>((size_t(next) + 15) / 16 * 16, 16));
  std::vector<float> soa(3 * size_t(vertex_stride_), 0.0f);
  for (size_t v = 0; v < distinct_vertices_.size(); ++v) {
    const uint32_t n = number[v];
    if (n == unnumbered) continue;  // not a corner of any triangle (cannot happen: they come from corners)
    soa[n] = distinct_vertices_[v].x;
    soa[vertex_stride_ + n] = distinct_vertices_[v].y;
    soa[2 * size_t(vertex_stride_) + n] = distinct_vertices_[v].z;
  }
  replace_static(vertices_, vertices_bytes_, soa.data(), soa.size() * sizeof(float), "vertex table");
  replace_static(corners_, corners_bytes_, c.data(), c.size() * sizeof(uint32_t), "corners by key id");
  replace_static(key_material_, key_material_bytes_, material.data(), material.size() * sizeof(uint32_t),
                 "materials by key id");
  replace_static(key_mirror_, key_mirror_bytes_, mirror.data(), mirror.size() * sizeof(uint32_t), "mirrors by key id");
  static_assert(sizeof(Vec3) == 12 && sizeof(Vec2) == 8);
  replace_static(positions_, positions_bytes_, positions.data(), positions.size() * sizeof(Vec3), "positions");
  replace_static(normals_, normals_bytes_, normals.data(), normals.size() * sizeof(Vec3), "normals");
  if (uvs) replace_static(uvs_, uvs_bytes_, uv.data(), uv.size() * sizeof(Vec2), "texture coordinates");
}

void DeviceScene::replace_static(cl::Buffer& b, size_t& bytes, const void* data, size_t size, const char* what) {
  if (b() && bytes == size) {
    rt_.write(b, 0, size, data, what);
    return;
  }
  const bool had = b() != nullptr;
  cl_int err = CL_SUCCESS;
  size_t alloc = std::max<size_t>(size, 16);
  b = cl::Buffer(rt_.context(), CL_MEM_READ_ONLY, alloc, nullptr, &err);
  cl_check(err, (std::string("clCreateBuffer(") + what + ")").c_str());
  rt_.write(b, 0, size, data, what);
  if (had) scene_bytes_ -= std::max<size_t>(bytes, 16);
  scene_bytes_ += alloc;
  bytes = size;
}

void DeviceScene::update_light(uint32_t index, const Light& l) {
  scene_.lights.at(index) = l;
  StLight d = device_light(l);
  rt_.write(lights_, index * sizeof(StLight), sizeof d, &d, "lights");
}

void DeviceScene::use_environment(EnvmapKind kind, int size, bool box) {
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
  // the glossy chain only when a material or a mirror reflects with roughness (nothing more than needed)
  const bool glossy = std::any_of(scene_.materials.begin(), scene_.materials.end(),
                                  [](const Material& mt) { return mt.reflectivity > 0 && mt.roughness > 0; }) ||
                      std::any_of(scene_.mirrors.begin(), scene_.mirrors.end(),
                                  [](const Mirror& mr) { return mr.reflectivity > 0 && mr.roughness > 0; });
  std::string request = std::to_string(int(want)) + "/" + std::to_string(size) + "/" + (boxed ? "box" : "distant") +
                        (glossy ? "/glossy" : "");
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
  if (glossy) {  // the prefiltered levels and the split-sum table (kernels/glossy.cl)
    std::vector<float> block = glossy_block(rt_, m);
    texels.insert(texels.end(), block.begin(), block.end());
  }
  env_ = upload_static(texels, "environment map");
  env_kind_ = uint32_t(m.kind) | (boxed ? ST_ENV_BOX : 0u) | (glossy ? ST_ENV_GLOSSY : 0u);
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

void DeviceScene::set_environment_map(EnvironmentMap map) {
  scene_.environment.map = std::move(map);
  env_uploaded_ = false;
  if (scene_.environment.map.rgba.empty()) env_kind_ = ST_ENV_NONE;
}

}  // namespace strata::detail
