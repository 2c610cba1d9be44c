// strata — a mesh as loaders produce it, before the object transform places it in the scene.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "strata/scene.hpp"

namespace strata {

struct MeshData {
  // Triangle t: vertices 3t..3t+2, counter-clockwise seen from the front; one normal per vertex.
  std::vector<Vec3> positions;
  std::vector<Vec3> normals;
  std::vector<uint32_t> triangle_material;  // into `materials`
  std::vector<Material> materials;

  std::size_t triangle_count() const { return triangle_material.size(); }
};

// Imports an OBJ (+MTL), glTF 2.0 (.gltf/.glb) or other Assimp-readable mesh. Triangles keep the
// file's face order (meshes concatenated in node-traversal order, node transforms applied).
// Throws strata::Error naming the file.
MeshData import_mesh(const std::string& path);

// Built-in primitives, centred on the origin, front faces outward, analytic normals, one default
// material. Sizes must be positive and finite; segment counts as documented in scene-format.md.
MeshData make_plane(float width, float depth, int segments_x, int segments_z);  // XZ, faces +Y
MeshData make_quad(float width, float height, int segments_x, int segments_y);  // XY, faces +Z
MeshData make_box(Vec3 size);
MeshData make_sphere(float radius, int segments, int rings);
// Ring around the Y axis in the XZ plane; `segments` around Y, `rings` around the tube.
MeshData make_torus(float major_radius, float minor_radius, int segments, int rings);

}  // namespace strata
