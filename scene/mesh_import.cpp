#include <assimp/GltfMaterial.h>
#include <assimp/material.h>
#include <assimp/postprocess.h>
#include <assimp/scene.h>

#include <algorithm>
#include <assimp/Importer.hpp>
#include <cerrno>
#include <cfloat>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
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

// One logical OBJ line: `\` at the end continues it on the next; '#' starts a comment.
bool next_obj_line(std::istream& in, std::string& line, int& no, int& first_no) {
  line.clear();
  first_no = no + 1;
  std::string part;
  bool any = false;
  while (std::getline(in, part)) {
    ++no;
    any = true;
    if (!part.empty() && part.back() == '\r') part.pop_back();
    if (!part.empty() && part.back() == '\\') {
      part.pop_back();
      line += part + ' ';
      continue;
    }
    line += part;
    break;
  }
  if (auto hash = line.find('#'); hash != std::string::npos) line.erase(hash);
  return any;
}

bool parse_double(const std::string& tok, double& v) {
  const char* b = tok.c_str();
  char* e = nullptr;
  errno = 0;
  v = std::strtod(b, &e);
  return e != b && *e == '\0';
}

bool parse_index(const std::string& tok, long long& v) {
  const char* b = tok.c_str();
  char* e = nullptr;
  errno = 0;
  v = std::strtoll(b, &e, 10);
  return e != b && *e == '\0' && errno == 0;
}

// OBJ and MTL are text: a control character (other than tab and carriage return) is refused with
// its line before Assimp reads the file, whose OBJ and MTL parsers crash on some of them (a NUL
// in a material library made it write through a null pointer).
void check_text_file(const fs::path& path, const std::string& what) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw Error(path.string() + ": cannot open " + what + ": " + std::strerror(errno));
  std::string line;
  for (int no = 1; std::getline(in, line); ++no)
    for (unsigned char c : line)
      if ((c < 0x20 && c != '\t' && c != '\r') || c == 0x7f) {
        char hex[8];
        std::snprintf(hex, sizeof hex, "0x%02x", unsigned(c));
        throw Error(path.string() + ":" + std::to_string(no) + ": control character " + hex + " in " + what +
                    " (a text file)");
      }
  if (in.bad()) throw Error(path.string() + ": cannot read " + what + ": " + std::strerror(errno));
}

// What Assimp does not say, or says without a line: a missing .mtl or an undefined `usemtl`
// (Assimp only logs them and goes on with grey faces: a transparency renderer must not lose alphas
// silently), a vertex that is not three finite float coordinates, a face index of 0 or outside the
// vertices the file defines (positive: 1..count of the whole file, as Assimp resolves them after
// reading; negative: relative to the vertices read so far). Every error names the line.
void check_obj(const std::string& path) {
  check_text_file(path, "mesh file");
  std::ifstream in(path, std::ios::binary);
  if (!in) throw Error(path + ": cannot open mesh file: " + std::strerror(errno));
  struct Ref {
    int line;
    int kind;  // 0 position, 1 texture coordinate, 2 normal
    long long index;
  };
  static const char* kKind[3] = {"vertex", "texture coordinate", "normal"};
  static const char* kKinds[3] = {"vertices", "texture coordinates", "normals"};
  std::vector<Ref> positive;  // checked against the file's totals at the end
  long long count[3] = {0, 0, 0};
  std::vector<std::pair<int, std::string>> libs, uses;
  std::string line;
  int no = 0, at = 0;
  auto fail = [&](int line_no, const std::string& what) -> void {
    throw Error(path + ":" + std::to_string(line_no) + ": " + what);
  };
  while (next_obj_line(in, line, no, at)) {
    std::istringstream ls(line);
    std::string word;
    if (!(ls >> word)) continue;
    if (word == "mtllib" || word == "usemtl") {
      std::string rest;
      std::getline(ls, rest);
      (word == "mtllib" ? libs : uses).emplace_back(at, trim(rest));
    } else if (word == "v") {
      std::string tok;
      for (int k = 0; k < 3; ++k) {
        if (!(ls >> tok)) fail(at, "a vertex needs three coordinates (x y z)");
        double v = 0;
        if (!parse_double(tok, v)) fail(at, "vertex coordinate '" + tok.substr(0, 32) + "' is not a number");
        if (!std::isfinite(v)) fail(at, "vertex coordinate " + tok.substr(0, 32) + " is not finite");
        if (std::fabs(v) > double(FLT_MAX)) fail(at, "vertex coordinate " + tok.substr(0, 32) + " is too large for a float");
      }
      ++count[0];
    } else if (word == "vt" || word == "vn") {
      ++count[word == "vt" ? 1 : 2];
    } else if (word == "f" || word == "l" || word == "p") {
      std::string tok;
      while (ls >> tok) {
        std::size_t b = 0;
        for (int kind = 0; kind < 3 && b <= tok.size(); ++kind) {
          std::size_t e = std::min(tok.find('/', b), tok.size());
          const std::string part = tok.substr(b, e - b);
          b = e + 1;
          if (part.empty()) {
            if (kind == 0) fail(at, "face element '" + tok.substr(0, 32) + "' has no vertex index");
            continue;
          }
          long long idx = 0;
          if (!parse_index(part, idx)) fail(at, std::string(kKind[kind]) + " index '" + part.substr(0, 32) + "' is not an integer");
          if (idx == 0) fail(at, std::string(kKind[kind]) + " index 0: OBJ indices count from 1");
          if (idx < 0 && -idx > count[kind])
            fail(at, std::string(kKind[kind]) + " index " + part + " reaches before the first " + kKind[kind] + " (" +
                         std::to_string(count[kind]) + " defined so far)");
          if (idx > 0) positive.push_back({at, kind, idx});
        }
      }
    }
  }
  if (in.bad()) throw Error(path + ": cannot read mesh file: " + std::strerror(errno));
  for (const Ref& r : positive)
    if (r.index > count[r.kind])
      fail(r.line, std::string(kKind[r.kind]) + " index " + std::to_string(r.index) + " is beyond the file's " +
                       std::to_string(count[r.kind]) + " " + (count[r.kind] == 1 ? kKind : kKinds)[r.kind]);

  std::set<std::string> defined;
  for (const auto& [lno, lib] : libs) {
    fs::path p = fs::path(path).parent_path() / lib;
    std::ifstream mtl(p);
    std::error_code ec;
    if (!mtl || fs::is_directory(p, ec))
      throw Error(path + ":" + std::to_string(lno) + ": material library '" + lib + "' not found (" + p.string() + ")");
    check_text_file(p, "material library");
    while (std::getline(mtl, line)) {
      std::istringstream ls(line);
      std::string word, rest;
      ls >> word;
      std::getline(ls, rest);
      if (word == "newmtl") defined.insert(trim(rest));
    }
  }
  for (const auto& [lno, name] : uses)
    if (!defined.count(name))
      throw Error(path + ":" + std::to_string(lno) + ": material '" + name + "' is not defined in " +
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
  if (!fs::exists(path, ec)) throw Error("mesh file '" + path + "' not found");
  if (!fs::is_regular_file(path, ec)) throw Error("mesh file '" + path + "' is not a regular file");
  const std::string ext = lower_ext(path);
  if (ext == ".obj") check_obj(path);

  Assimp::Importer importer;
  importer.SetPropertyFloat(AI_CONFIG_PP_GSN_MAX_SMOOTHING_ANGLE, 80.0f);  // keep hard edges hard
  // No step that reorders faces or meshes: the triangle order is the scene's list order (objects'
  // ranges, the painter's draw order), though depth ties go by key id, not by it.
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
            throw Error("mesh '" + path + "': triangle " + std::to_string(out.triangle_material.size()) +
                        " has a vertex with a non-finite coordinate (after the file's node transforms)");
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
