#include <assimp/GltfMaterial.h>
#include <assimp/material.h>
#include <assimp/postprocess.h>
#include <assimp/scene.h>

#include <algorithm>
#include <assimp/Importer.hpp>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <glm/glm.hpp>
#include <set>
#include <sstream>
#include <utility>

#include "mesh_data.hpp"
#include "strata/error.hpp"

namespace strata {
namespace {

namespace fs = std::filesystem;

std::string one_line(std::string s) {
  std::replace(s.begin(), s.end(), '\n', ' ');
  std::replace(s.begin(), s.end(), '\r', ' ');
  while (!s.empty() && s.back() == ' ') s.pop_back();
  return s;
}

std::string lower_ext(const std::string& path) {
  std::string e = fs::path(path).extension().string();
  std::transform(e.begin(), e.end(), e.begin(), [](unsigned char c) { return char(std::tolower(c)); });
  return e;
}

std::string trim(const std::string& s) {
  auto b = s.find_first_not_of(" \t\r");
  if (b == std::string::npos) return {};
  return s.substr(b, s.find_last_not_of(" \t\r") - b + 1);
}

// Assimp only logs a missing .mtl or an undefined `usemtl` and goes on with grey faces; a
// transparency renderer must not lose alphas silently, so check the references first.
void check_obj_materials(const std::string& path) {
  std::ifstream in(path);
  std::string line;
  std::vector<std::pair<int, std::string>> libs, uses;
  for (int no = 1; std::getline(in, line); ++no) {
    std::istringstream ls(line);
    std::string word;
    ls >> word;
    std::string rest;
    std::getline(ls, rest);
    if (word == "mtllib") libs.emplace_back(no, trim(rest));
    else if (word == "usemtl") uses.emplace_back(no, trim(rest));
  }
  std::set<std::string> defined;
  for (const auto& [no, lib] : libs) {
    fs::path p = fs::path(path).parent_path() / lib;
    std::ifstream mtl(p);
    if (!mtl)
      throw Error(path + ":" + std::to_string(no) + ": material library '" + lib + "' not found (" +
                  p.string() + ")");
    while (std::getline(mtl, line)) {
      std::istringstream ls(line);
      std::string word, rest;
      ls >> word;
      std::getline(ls, rest);
      if (word == "newmtl") defined.insert(trim(rest));
    }
  }
  for (const auto& [no, name] : uses)
    if (!defined.count(name))
      throw Error(path + ":" + std::to_string(no) + ": material '" + name + "' is not defined in " +
                  (libs.empty() ? std::string("any mtllib (the file names none)") : "its mtllib files"));
}

float clamp01(float v, float fallback) { return std::isfinite(v) ? std::clamp(v, 0.0f, 1.0f) : fallback; }
float nonneg(float v, float fallback) { return std::isfinite(v) ? std::max(v, 0.0f) : fallback; }

Material convert_material(const aiMaterial& am, bool gltf) {
  Material m;
  aiString name;
  if (am.Get(AI_MATKEY_NAME, name) == AI_SUCCESS) m.name = name.C_Str();
  aiColor4D c(m.color.x, m.color.y, m.color.z, 1);
  aiString mode;
  if (am.Get(AI_MATKEY_GLTF_ALPHAMODE, mode) == AI_SUCCESS) gltf = true;
  if (gltf) {
    if (am.Get(AI_MATKEY_BASE_COLOR, c) != AI_SUCCESS) am.Get(AI_MATKEY_COLOR_DIFFUSE, c);
    std::string alpha_mode = mode.length ? mode.C_Str() : "OPAQUE";
    float cutoff = 0.5f;
    am.Get(AI_MATKEY_GLTF_ALPHACUTOFF, cutoff);
    // MASK with a constant factor cuts all or nothing; the triangle stays (ids are stable).
    m.alpha = alpha_mode == "BLEND" ? c.a : alpha_mode == "MASK" ? (c.a >= cutoff ? 1.0f : 0.0f) : 1.0f;
  } else {
    aiColor3D kd(m.color.x, m.color.y, m.color.z), ks(0, 0, 0);
    am.Get(AI_MATKEY_COLOR_DIFFUSE, kd);
    c = aiColor4D(kd.r, kd.g, kd.b, 1);
    float opacity = 1, transparency = 0;
    if (am.Get(AI_MATKEY_OPACITY, opacity) == AI_SUCCESS) m.alpha = opacity;
    else if (am.Get(AI_MATKEY_TRANSPARENCYFACTOR, transparency) == AI_SUCCESS) m.alpha = 1 - transparency;
    if (am.Get(AI_MATKEY_COLOR_SPECULAR, ks) == AI_SUCCESS) m.specular = nonneg((ks.r + ks.g + ks.b) / 3, 0);
    float ns = 0;
    if (am.Get(AI_MATKEY_SHININESS, ns) == AI_SUCCESS && std::isfinite(ns) && ns > 0) m.shininess = ns;
  }
  m.color = {nonneg(c.r, 0.8f), nonneg(c.g, 0.8f), nonneg(c.b, 0.8f)};
  m.alpha = clamp01(m.alpha, 1);
  return m;
}

glm::mat4 to_glm(const aiMatrix4x4& a) {
  glm::mat4 m;
  for (int r = 0; r < 4; ++r)
    for (int c = 0; c < 4; ++c) m[c][r] = a[unsigned(r)][unsigned(c)];
  return m;
}

glm::vec3 unit_or(glm::vec3 v, glm::vec3 fallback) {
  float len = glm::length(v);
  return std::isfinite(len) && len > 0 ? v / len : fallback;
}

}  // namespace

MeshData import_mesh(const std::string& path) {
  std::error_code ec;
  if (!fs::is_regular_file(path, ec)) throw Error("mesh file '" + path + "' not found");
  const std::string ext = lower_ext(path);
  if (ext == ".obj") check_obj_materials(path);

  Assimp::Importer importer;
  importer.SetPropertyFloat(AI_CONFIG_PP_GSN_MAX_SMOOTHING_ANGLE, 80.0f);  // keep hard edges hard
  // No step that reorders faces or meshes: the triangle order is the primitive id.
  const unsigned flags = aiProcess_Triangulate | aiProcess_GenSmoothNormals | aiProcess_ValidateDataStructure;
  const aiScene* sc = importer.ReadFile(path, flags);
  if (!sc || !sc->mRootNode || (sc->mFlags & AI_SCENE_FLAGS_INCOMPLETE))
    throw Error("cannot load mesh '" + path + "': " + one_line(importer.GetErrorString()));

  MeshData out;
  const bool gltf = ext == ".gltf" || ext == ".glb";
  for (unsigned i = 0; i < sc->mNumMaterials; ++i) out.materials.push_back(convert_material(*sc->mMaterials[i], gltf));
  if (out.materials.empty()) out.materials.push_back(Material{});

  // Depth-first, children in order; explicit stack so deep hierarchies cannot overflow.
  std::vector<std::pair<const aiNode*, glm::mat4>> stack{{sc->mRootNode, to_glm(sc->mRootNode->mTransformation)}};
  while (!stack.empty()) {
    auto [node, xf] = stack.back();
    stack.pop_back();
    for (unsigned c = node->mNumChildren; c-- > 0;)
      stack.emplace_back(node->mChildren[c], xf * to_glm(node->mChildren[c]->mTransformation));
    const glm::mat3 nxf = glm::transpose(glm::inverse(glm::mat3(xf)));
    const bool mirrored = glm::determinant(glm::mat3(xf)) < 0;  // keeps front faces outward
    for (unsigned k = 0; k < node->mNumMeshes; ++k) {
      const aiMesh& mesh = *sc->mMeshes[node->mMeshes[k]];
      const uint32_t mat = mesh.mMaterialIndex < out.materials.size() ? mesh.mMaterialIndex : 0;
      for (unsigned f = 0; f < mesh.mNumFaces; ++f) {
        const aiFace& face = mesh.mFaces[f];
        if (face.mNumIndices != 3) continue;  // points and lines do not rasterize
        glm::vec3 p[3], n[3];
        for (int v = 0; v < 3; ++v) {
          const aiVector3D& a = mesh.mVertices[face.mIndices[v]];
          p[v] = glm::vec3(xf * glm::vec4(a.x, a.y, a.z, 1));
          if (!std::isfinite(p[v].x) || !std::isfinite(p[v].y) || !std::isfinite(p[v].z))
            throw Error("mesh '" + path + "' has a vertex with a non-finite coordinate");
        }
        const glm::vec3 face_n = unit_or(glm::cross(p[1] - p[0], p[2] - p[0]) * (mirrored ? -1.0f : 1.0f), {0, 0, 1});
        for (int v = 0; v < 3; ++v) {
          glm::vec3 nn = face_n;
          if (mesh.mNormals) {
            const aiVector3D& a = mesh.mNormals[face.mIndices[v]];
            nn = unit_or(nxf * glm::vec3(a.x, a.y, a.z), face_n);
          }
          n[v] = nn;
        }
        if (mirrored) {
          std::swap(p[1], p[2]);
          std::swap(n[1], n[2]);
        }
        for (int v = 0; v < 3; ++v) {
          out.positions.push_back({p[v].x, p[v].y, p[v].z});
          out.normals.push_back({n[v].x, n[v].y, n[v].z});
        }
        out.triangle_material.push_back(mat);
      }
    }
  }
  if (out.triangle_material.empty()) throw Error("mesh '" + path + "' has no triangles");
  return out;
}

}  // namespace strata
