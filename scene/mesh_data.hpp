// strata — a mesh as loaders produce it, before the object transform places it in the scene.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "strata/scene.hpp"

namespace strata {

// A camera a mesh file defines, in the file's world space (node transforms applied).
struct MeshCamera {
  std::string name;   // its node's name
  Camera camera;
  float aspect = 0;   // width / height the file asks for, 0 when it gives none
};

struct MeshData {
  // Triangle t: vertices 3t..3t+2, counter-clockwise seen from the front; one normal per vertex.
  std::vector<Vec3> positions;
  std::vector<Vec3> normals;
  std::vector<uint32_t> triangle_material;  // into `materials`
  std::vector<Material> materials;
  // Empty, or one texture coordinate per vertex (strata's convention: v downwards from the
  // image's top row); Material::texture indexes `textures`.
  std::vector<Vec2> uvs;
  std::vector<Texture> textures;
  // Per material, the reflectivity its metallic/roughness stands for when the scene has an
  // environment (docs/scene-format.md), or -1 when the file gives none; empty for primitives.
  std::vector<float> environment_reflectivity;
  // Per material, the roughness and Schlick F0 a glTF metallic/roughness material takes under an
  // environment (docs/scene-format.md), or -1 (and f0.x −1) when the file gives none.
  std::vector<float> environment_roughness;
  std::vector<Vec3> environment_f0;
  std::vector<MeshCamera> cameras;  // in file order
  std::vector<Light> lights;        // in file order

  std::size_t triangle_count() const { return triangle_material.size(); }
};

// Whether the file is glTF 2.0 by its content: the binary container's magic "glTF", or a JSON
// object with an "asset" member. Never throws (an unreadable file is not glTF).
bool is_gltf_file(const std::string& path);

// Imports an OBJ (+MTL), glTF 2.0 (.gltf/.glb, or any file that is glTF by content) or other
// Assimp-readable mesh. Triangles keep the file's face order (meshes concatenated in
// node-traversal order, node transforms applied); textures are read with OpenImageIO. What the
// file holds and strata does not import is one warning per kind on stderr. Throws strata::Error
// naming the file (and the material, for its textures).
MeshData import_mesh(const std::string& path);

// An image file as a texture: 8-bit RGBA, row 0 on top (1 channel is grey, 2 grey and alpha, 3
// RGB, 4 and more RGBA; 16-bit rounded; float and half linear, encoded to sRGB for colour,
// `srgb`). `mem`: the file's bytes, already in memory. Throws strata::Error starting with `what`.
Texture read_texture(const std::string& file, const std::string& name, const std::vector<uint8_t>* mem, bool srgb,
                     const std::string& what);

// Built-in primitives, centred on the origin, front faces outward, analytic normals, texture
// coordinates over each surface (docs/scene-format.md), one default material. Sizes must be positive and finite; segment counts as documented in scene-format.md.
MeshData make_plane(float width, float depth, int segments_x, int segments_z);  // XZ, faces +Y
MeshData make_quad(float width, float height, int segments_x, int segments_y);  // XY, faces +Z
MeshData make_box(Vec3 size);
MeshData make_sphere(float radius, int segments, int rings);
// Ring around the Y axis in the XZ plane; `segments` around Y, `rings` around the tube.
MeshData make_torus(float major_radius, float minor_radius, int segments, int rings);

}  // namespace strata
