// strata tests — writing the asset files the import tests load: images with OpenImageIO, glTF 2.0
// documents (.gltf with an external buffer, or .glb with everything in one container) built
// accessor by accessor, and plain text files (OBJ, MTL).
#pragma once

#include <OpenImageIO/imageio.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdint>
#include <cstring>
#include <fstream>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

namespace strata_test {

// `channels` values per texel, row 0 on top, in `format` (UINT8, UINT16 or FLOAT data).
inline void write_image_file(const std::string& path, int width, int height, int channels, OIIO::TypeDesc format,
                             const void* data) {
  auto out = OIIO::ImageOutput::create(path);
  ASSERT_TRUE(out) << path << ": " << OIIO::geterror();
  OIIO::ImageSpec spec(width, height, channels, format);
  spec.attribute("oiio:UnassociatedAlpha", 1);  // the values as given: straight alpha
  ASSERT_TRUE(out->open(path, spec)) << path << ": " << out->geterror();
  ASSERT_TRUE(out->write_image(format, data)) << path << ": " << out->geterror();
  ASSERT_TRUE(out->close());
}

inline void write_png(const std::string& path, int width, int height, int channels, const std::vector<uint8_t>& px) {
  ASSERT_EQ(px.size(), std::size_t(width * height * channels));
  write_image_file(path, width, height, channels, OIIO::TypeDesc::UINT8, px.data());
}

inline std::string read_bytes(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return std::string((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
}

inline void write_text(const std::string& path, const std::string& text) {
  std::ofstream out(path, std::ios::binary);
  out << text;
}

// A glTF document with one binary buffer.
class Gltf {
 public:
  nlohmann::json doc = {{"asset", {{"version", "2.0"}}}, {"scene", 0}, {"scenes", {{{"nodes", nlohmann::json::array()}}}}};

  // A buffer view of `bytes` (4-byte aligned), its index.
  int view(const void* data, std::size_t bytes) {
    while (bin_.size() % 4) bin_.push_back('\0');
    const std::size_t at = bin_.size();
    bin_.append(static_cast<const char*>(data), bytes);
    doc["bufferViews"].push_back({{"buffer", 0}, {"byteOffset", at}, {"byteLength", bytes}});
    return int(doc["bufferViews"].size() - 1);
  }
  // A float accessor of `type` ("VEC3", "VEC2"); POSITION accessors get their min and max.
  int floats(const std::vector<float>& v, const std::string& type) {
    const int n = type == "VEC3" ? 3 : type == "VEC2" ? 2 : 1;
    nlohmann::json a = {{"bufferView", view(v.data(), v.size() * 4)}, {"componentType", 5126},
                        {"count", v.size() / std::size_t(n)}, {"type", type}};
    if (n == 3) {
      std::vector<float> lo(3, 1e30f), hi(3, -1e30f);
      for (std::size_t i = 0; i < v.size(); ++i) lo[i % 3] = std::min(lo[i % 3], v[i]), hi[i % 3] = std::max(hi[i % 3], v[i]);
      a["min"] = lo;
      a["max"] = hi;
    }
    doc["accessors"].push_back(a);
    return int(doc["accessors"].size() - 1);
  }
  int indices(const std::vector<uint16_t>& v) {
    doc["accessors"].push_back({{"bufferView", view(v.data(), v.size() * 2)}, {"componentType", 5123},
                                {"count", v.size()}, {"type", "SCALAR"}});
    return int(doc["accessors"].size() - 1);
  }
  // A mesh of one primitive; its index.
  int mesh(const std::vector<float>& positions, const std::vector<float>& uvs, const std::vector<uint16_t>& idx,
           int material, const std::vector<float>& uvs1 = {}) {
    nlohmann::json attributes = {{"POSITION", floats(positions, "VEC3")}};
    if (!uvs.empty()) attributes["TEXCOORD_0"] = floats(uvs, "VEC2");
    if (!uvs1.empty()) attributes["TEXCOORD_1"] = floats(uvs1, "VEC2");
    nlohmann::json prim = {{"attributes", attributes}, {"indices", indices(idx)}};
    if (material >= 0) prim["material"] = material;
    doc["meshes"].push_back({{"primitives", {prim}}});
    return int(doc["meshes"].size() - 1);
  }
  // A node (a root node unless `parent` >= 0); its index.
  int node(nlohmann::json n, int parent = -1) {
    doc["nodes"].push_back(std::move(n));
    const int i = int(doc["nodes"].size() - 1);
    if (parent < 0) doc["scenes"][0]["nodes"].push_back(i);
    else doc["nodes"][std::size_t(parent)]["children"].push_back(i);
    return i;
  }
  // An image: a file next to the document (`uri`), or (embed) its bytes in the buffer.
  int image(const std::string& uri, const std::string& file_bytes, bool embed) {
    if (embed) doc["images"].push_back({{"bufferView", view(file_bytes.data(), file_bytes.size())}, {"mimeType", "image/png"}});
    else doc["images"].push_back({{"uri", uri}});
    return int(doc["images"].size() - 1);
  }

  // .gltf + the buffer as `bin_name` beside it.
  void write_gltf(const std::string& path, const std::string& bin_name) {
    nlohmann::json d = doc;
    d["buffers"] = {{{"uri", bin_name}, {"byteLength", bin_.size()}}};
    write_text(path.substr(0, path.find_last_of('/') + 1) + bin_name, bin_);
    write_text(path, d.dump(1));
  }
  void write_glb(const std::string& path) {
    nlohmann::json d = doc;
    std::string bin = bin_;
    while (bin.size() % 4) bin.push_back('\0');
    d["buffers"] = {{{"byteLength", bin.size()}}};
    std::string text = d.dump();
    while (text.size() % 4) text.push_back(' ');
    std::string out = "glTF";
    auto u32 = [&](uint32_t v) { out.append(reinterpret_cast<const char*>(&v), 4); };
    u32(2);
    u32(uint32_t(12 + 8 + text.size() + 8 + bin.size()));
    u32(uint32_t(text.size()));
    u32(0x4E4F534Au);  // JSON
    out += text;
    u32(uint32_t(bin.size()));
    u32(0x004E4942u);  // BIN
    out += bin;
    write_text(path, out);
  }

 private:
  std::string bin_;
};

}  // namespace strata_test
