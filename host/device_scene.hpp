// strata — the scene on the device: its uploads, its edits between frames, the triangles' key
// ids and the environment map the shading samples. A Renderer owns one; every frame's passes
// (Pipeline) read it.
#pragma once

#include <utility>
#include <vector>

#include <glm/glm.hpp>

#include "runtime.hpp"
#include "strata/scene.hpp"
#include "strata/types.hpp"
#include "shared.h"

namespace strata::detail {

// A material and a light as the kernels see them.
StMaterial device_material(const Material& m);
StLight device_light(const Light& l);

// Each distinct position of `corners` once (by its bits, so that equal positions transform to
// equal bits), in order of first use, and each corner's index into them.
struct VertexTable {
  std::vector<Vec3> vertices;
  std::vector<uint32_t> corner;
};
VertexTable index_vertices(const std::vector<Vec3>& corners);

// Throws BadInput, before any device work, for an environment request (RenderOptions::envmap,
// envmap_size) that use_environment would refuse.
void check_environment_request(const Environment& env, EnvmapKind kind, int size);

class DeviceScene {
 public:
  // Validates the scene (strata::validate: BadInput naming the field) before any device work,
  // then uploads it.
  DeviceScene(Runtime& rt, Scene scene);
  DeviceScene(const DeviceScene&) = delete;
  DeviceScene& operator=(const DeviceScene&) = delete;

  const Scene& scene() const { return scene_; }

  // Scene changes between frames, written in place into the uploaded buffers (the scene's copy
  // follows). update_object replaces object `object`'s vertices (3 per triangle, its triangle
  // count unchanged) and its centre. Both it and update_material rank the triangles again (the
  // key ids are a function of positions, normals and materials).
  void update_object(uint32_t object, const std::vector<Vec3>& positions, const std::vector<Vec3>& normals);
  void update_material(uint32_t index, const Material& m);
  void update_light(uint32_t index, const Light& l);
  void set_camera(const Camera& c) { scene_.camera = c; }
  void set_mirror(uint32_t index, const Mirror& m) { scene_.mirrors.at(index) = m; }

  // The environment map the shading samples, converted to `kind` (RenderOptions::envmap) at
  // `size` (RenderOptions::envmap_size; 0: the default size) and, with `box` and a scene box,
  // looked up box-projected; uploaded once per (kind, size, box). Checks check_environment_request.
  void use_environment(EnvmapKind kind, int size = 0, bool box = true);
  // A dynamic environment's cube map, once rendered (dynamic_cube_map.cpp); it is uploaded anew.
  // An empty map (to be rendered again) means no environment until then.
  void set_environment_map(EnvironmentMap map);
  // The environment the shading samples now (after use_environment).
  struct EnvironmentView {
    const cl::Buffer* buffer;
    uint32_t kind;  // ST_ENV_NONE, or the kind with ST_ENV_BOX for a box-projected lookup
    int width, height;
    float intensity;
  };
  EnvironmentView environment_view() const {
    return {&env_, env_kind_, env_width_, env_height_, scene_.environment.intensity};
  }

  // The device copies the shading reads (kernels/tile.cl SHADE_INPUT_ARGS), per triangle in
  // key-id order (the order setup's records are in: a tile's records read nearby entries).
  // Positions and normals: 3 a triangle.
  const cl::Buffer& positions() const { return positions_; }
  const cl::Buffer& normals() const { return normals_; }
  // Each key id's material index: shading reads it from a setup record's key id, and records come
  // in key-id order (spatially coherent), where a lookup by primitive index would jump about.
  const cl::Buffer& key_materials() const { return key_material_; }
  const cl::Buffer& materials() const { return materials_; }
  // Whether a material has a coloured (non-white) transmittance: the frame then runs the tint
  // variant of the kernels (Runtime::use_tint), which composites per channel.
  bool tinted() const {
    for (const Material& m : scene_.materials)
      if (m.tinted()) return true;
    return false;
  }
  // Whether shading reads the setup records' barycentric planes: a Phong material (its normals,
  // positions and the environment are interpolated) or a textured one (its texture coordinates).
  // An unlit, untextured scene's records go without them (kernels/setup.cl setup_emit).
  bool shading_reads_planes() const {
    for (const Material& m : scene_.materials)
      if (m.model == ShadingModel::Phong || m.texture >= 0) return true;
    return false;
  }
  const cl::Buffer& lights() const { return lights_; }
  uint32_t light_count() const { return uint32_t(scene_.lights.size()); }
  // Texturing: 6 floats of texture coordinates per triangle (in key-id order), the StTexture records, the
  // texel pool with every mip level (kernels/texture_sample.inc.cl).
  const cl::Buffer& uvs() const { return uvs_; }
  const cl::Buffer& textures() const { return textures_; }
  const cl::Buffer& texels() const { return texels_; }
  // The device memory they take (counted in scene_bytes too).
  size_t texture_bytes() const { return texture_bytes_; }
  // Per key id: the index of the mirror its triangle belongs to, or ST_NONE.
  const cl::Buffer& key_mirrors() const { return key_mirror_; }

  // The key id of each triangle (strata::key_ids of the scene as edited) and its inverse (key id →
  // triangle index), on the host and on the device.
  const std::vector<uint32_t>& key_ids() const { return key_ids_; }
  const std::vector<uint32_t>& primitive_of_key() const { return primitive_of_key_; }
  const cl::Buffer& key_ids_buffer() const { return key_ids_buf_; }
  const cl::Buffer& primitive_of_key_buffer() const { return primitive_of_key_buf_; }

  // The vertex table setup transforms (kernels/setup.cl setup_vertices): each distinct vertex
  // position once (equal bits), x, y and z in three blocks of vertex_stride() floats; and the
  // corners: per key id, 4 words (its three vertex indices, its primitive), corner_stride()
  // records. Both strides are multiples of 16 (whole vector blocks at either row width), padded
  // with zeros. A mesh's vertex is a corner of about six triangles: setup transforms it once.
  const cl::Buffer& vertices() const { return vertices_; }
  uint32_t vertex_count() const { return vertex_count_; }
  uint32_t vertex_stride() const { return vertex_stride_; }
  const cl::Buffer& corners() const { return corners_; }
  // The host time of every ranking since the last call (the first upload's, then edits').
  double take_rank_ms() { return std::exchange(pending_rank_ms_, 0.0); }

  // Each object's centre: the mean of its vertices (the painter's methods sort by it).
  const std::vector<glm::vec3>& object_centres() const { return object_centres_; }

  // A read-only device copy of static per-scene data (counted in scene_bytes).
  template <typename T>
  cl::Buffer upload_static(const std::vector<T>& v, const char* what);
  size_t scene_bytes() const { return scene_bytes_; }
  double upload_ms() const { return upload_ms_; }

 private:
  void upload_textures();
  void rank_triangles();  // key ids of the scene as it is now, uploaded (an edit: what changed)
  void index_vertices();  // the distinct vertices of the positions as they are now (corner_vertex_)
  // corners, materials, mirrors, positions, normals, uvs in key-id order, after both; and the
  // vertex table, numbered in the order key ids first use its vertices
  void upload_by_key();
  // A static buffer replaced: written in place when its size is unchanged
  void replace_static(cl::Buffer& b, size_t& bytes, const void* data, size_t size, const char* what);

  Runtime& rt_;
  Scene scene_;  // owned: frames outlive the caller's scene
  cl::Buffer positions_, normals_, materials_, lights_;
  cl::Buffer uvs_, textures_, texels_;
  size_t texture_bytes_ = 0;
  std::vector<uint32_t> key_ids_, primitive_of_key_;
  cl::Buffer key_ids_buf_, primitive_of_key_buf_;
  std::vector<Vec3> distinct_vertices_;   // index_vertices: in the order the scene first uses them
  std::vector<uint32_t> corner_vertex_;  // 3 per source triangle: indices into distinct_vertices_
  cl::Buffer vertices_, corners_;
  size_t primitive_of_key_bytes_ = 0, vertices_bytes_ = 0, corners_bytes_ = 0;
  uint32_t vertex_count_ = 0, vertex_stride_ = 16, corner_stride_ = 16;
  double pending_rank_ms_ = 0;
  double upload_ms_ = 0;
  size_t scene_bytes_ = 0;
  std::vector<glm::vec3> object_centres_;
  std::vector<uint32_t> triangle_mirror_;  // per source triangle: its mirror, or ST_NONE
  cl::Buffer key_material_, key_mirror_;
  size_t key_material_bytes_ = 0, key_mirror_bytes_ = 0, positions_bytes_ = 0, normals_bytes_ = 0, uvs_bytes_ = 0;
  cl::Buffer env_;
  uint32_t env_kind_ = ST_ENV_NONE;  // with ST_ENV_BOX for a box-projected lookup
  int env_width_ = 0, env_height_ = 0;
  std::string env_request_;  // the (kind, size, box) the upload was made for
  bool env_uploaded_ = false;
};

template <typename T>
cl::Buffer DeviceScene::upload_static(const std::vector<T>& v, const char* what) {
  cl_int err = CL_SUCCESS;
  size_t bytes = std::max<size_t>(v.size() * sizeof(T), 16);
  cl::Buffer b(rt_.context(), CL_MEM_READ_ONLY, bytes, nullptr, &err);
  cl_check(err, (std::string("clCreateBuffer(") + what + ")").c_str());
  rt_.write(b, 0, v.size() * sizeof(T), v.data(), what);
  scene_bytes_ += bytes;
  return b;
}

}  // namespace strata::detail
