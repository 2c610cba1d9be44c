// A glTF file as Blender exports one, rendered whole: a camera, a sun, a textured alpha-masked
// card (leaves cut out of a texture) and a transmissive sphere (glass) before a textured wall —
// the exact methods against the ray tracer, which loads the same file and samples the same
// textures; and the same file from the command line.
#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <string>
#include <vector>

#include "asset_writer.hpp"
#include "raytrace.hpp"
#include "strata/reference.hpp"
#include "strata/scene.hpp"
#include "test_support.hpp"

namespace {

namespace fs = std::filesystem;
using nlohmann::json;
using strata_test::Gltf;

// The scene's glTF: every piece a Blender export has for it.
void write_scene(const fs::path& dir) {
  // the card's texture: green leaves (opaque discs) on a cut-out background, 64×64
  std::vector<uint8_t> leaves, wall;
  for (int y = 0; y < 64; ++y)
    for (int x = 0; x < 64; ++x) {
      const float cx = float(x % 16) - 7.5f, cy = float(y % 16) - 7.5f;
      const bool leaf = cx * cx + 2.0f * cy * cy < 40.0f;
      leaves.insert(leaves.end(), {uint8_t(40 + 2 * (x % 16)), uint8_t(160 + 4 * (y % 16)), 30, uint8_t(leaf ? 255 : 0)});
      const bool line = x % 8 == 0 || y % 8 == 0;
      wall.insert(wall.end(), {uint8_t(line ? 60 : 200), uint8_t(line ? 60 : 150), uint8_t(line ? 60 : 90 + x), 255});
    }
  strata_test::write_png((dir / "leaves.png").string(), 64, 64, 4, leaves);
  strata_test::write_png((dir / "wall.png").string(), 64, 64, 4, wall);

  Gltf g;
  g.doc["extensionsUsed"] = {"KHR_lights_punctual", "KHR_materials_transmission", "KHR_materials_ior"};
  g.image("leaves.png", "", false);
  g.image("wall.png", "", false);
  g.doc["samplers"] = {{{"wrapS", 10497}, {"wrapT", 10497}}};  // REPEAT
  g.doc["textures"] = {{{"sampler", 0}, {"source", 0}}, {{"sampler", 0}, {"source", 1}}};
  g.doc["materials"] = {
      {{"name", "Leaves"}, {"alphaMode", "MASK"}, {"alphaCutoff", 0.5}, {"doubleSided", true},
       {"pbrMetallicRoughness", {{"baseColorTexture", {{"index", 0}}}, {"metallicFactor", 0}, {"roughnessFactor", 0.8}}}},
      {{"name", "Glass"}, {"pbrMetallicRoughness", {{"baseColorFactor", {0.8, 0.9, 1.0, 1.0}}, {"metallicFactor", 0}, {"roughnessFactor", 0}}},
       {"extensions", {{"KHR_materials_transmission", {{"transmissionFactor", 0.9}}}, {"KHR_materials_ior", {{"ior", 1.5}}}}}},
      {{"name", "Wall"}, {"pbrMetallicRoughness", {{"baseColorTexture", {{"index", 1}}}, {"metallicFactor", 0}}}}};
  // the card: 2×2 in the XY plane, two tiles of the texture across it
  const std::vector<float> quad = {-1, -1, 0, 1, -1, 0, 1, 1, 0, -1, 1, 0};
  const std::vector<float> quad_uv2 = {0, 2, 2, 2, 2, 0, 0, 0}, quad_uv1 = {0, 1, 1, 1, 1, 0, 0, 0};
  const std::vector<uint16_t> quad_idx = {0, 1, 2, 0, 2, 3};
  const int card = g.mesh(quad, quad_uv2, quad_idx, 0);
  const int wall_mesh = g.mesh(quad, quad_uv1, quad_idx, 2);
  // the sphere: radius 0.5, 24 segments × 12 rings, latitude-longitude coordinates
  std::vector<float> sp, suv;
  std::vector<uint16_t> sidx;
  const int seg = 24, rings = 12;
  for (int r = 0; r <= rings; ++r)
    for (int s = 0; s <= seg; ++s) {
      const float th = 3.14159265f * float(r) / rings, ph = 6.2831853f * float(s) / seg;
      sp.insert(sp.end(), {0.5f * std::sin(th) * std::sin(ph), 0.5f * std::cos(th), 0.5f * std::sin(th) * std::cos(ph)});
      suv.insert(suv.end(), {float(s) / seg, float(r) / rings});
    }
  for (int r = 0; r < rings; ++r)
    for (int s = 0; s < seg; ++s) {
      const uint16_t a = uint16_t(r * (seg + 1) + s), b = uint16_t(a + seg + 1);
      if (r > 0) sidx.insert(sidx.end(), {a, b, uint16_t(a + 1)});
      if (r < rings - 1) sidx.insert(sidx.end(), {uint16_t(a + 1), b, uint16_t(b + 1)});
    }
  const int sphere = g.mesh(sp, suv, sidx, 1);
  g.node({{"name", "Wall"}, {"mesh", wall_mesh}, {"translation", {0, 0.5, -1.5}}, {"scale", {3, 2, 1}}});
  g.node({{"name", "Card"}, {"mesh", card}, {"translation", {-0.6, 0.5, 0.2}}});
  g.node({{"name", "Ball"}, {"mesh", sphere}, {"translation", {0.7, 0.3, 0.6}}});
  g.doc["cameras"] = {{{"type", "perspective"}, {"perspective", {{"yfov", 0.7}, {"znear", 0.1}, {"zfar", 50}, {"aspectRatio", 1.3333}}}}};
  g.node({{"name", "Camera"}, {"camera", 0}, {"translation", {0, 0.6, 4.5}}});
  g.doc["extensions"] = {{"KHR_lights_punctual", {{"lights", {{{"type", "directional"}, {"color", {1, 1, 1}}, {"intensity", 1.0}}}}}}};
  // the sun shines down the node's −Z: tilted down towards the scene
  g.node({{"name", "Sun"}, {"rotation", {-0.3826834, 0, 0, 0.9238795}}, {"extensions", {{"KHR_lights_punctual", {{"light", 0}}}}}});
  g.write_gltf((dir / "scene.gltf").string(), "scene.bin");
}

class GltfScene : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("strata_gltf_scene_" + std::to_string(getpid()));
    fs::remove_all(dir_);
    fs::create_directories(dir_);
    write_scene(dir_);
  }
  void TearDown() override {
    std::error_code ec;
    if (!HasFailure()) fs::remove_all(dir_, ec);
  }
  fs::path dir_;
};

TEST_F(GltfScene, RendersLikeTheRayTracer) {
  strata::Scene s = strata::load_scene((dir_ / "scene.gltf").string());
  s.width = 160;
  s.height = 120;
  // what the file holds arrived: its camera, its sun, the masked card, the glass, two textures
  EXPECT_NEAR(s.camera.eye.z, 4.5f, 1e-6);
  ASSERT_EQ(s.lights.size(), 1u);
  ASSERT_EQ(s.textures.size(), 2u);
  bool glass = false;
  uint32_t leaves = ~0u;
  for (uint32_t i = 0; i < s.materials.size(); ++i) {
    const strata::Material& m = s.materials[i];
    if (m.texture >= 0 && m.alpha_cutoff == 0.5f) leaves = i;
    glass |= m.alpha < 0.5f && m.alpha > 0.0f;
  }
  const bool masked = leaves != ~0u;
  EXPECT_TRUE(masked) << "the leaves are alpha-tested";
  EXPECT_TRUE(glass) << "the transmissive sphere is transparent";

  strata::Image want = strata::detail::RayTracer(s).render(s.camera, s.width, s.height, {});
  strata::Renderer r(strata::test::context(), s);
  for (strata::Method m : {strata::Method::abuffer, strata::Method::peel}) {
    strata::RenderOptions o;
    o.method = m;
    strata::ImageError e = strata::image_error(r.render(o).image, want);
    RecordProperty("gltf_scene_" + strata::to_string(m) + "_over_1_255", std::to_string(e.over_1_255));
    // the exact methods composite what the ray tracer composites; the leaves' cut edges are where
    // a texel's alpha crosses 0.5, which the two may place a hair apart (docs/textures.md)
    EXPECT_LT(e.over_1_255, 0.005) << strata::to_string(m);
    EXPECT_LT(e.rmse, 0.01) << strata::to_string(m);
  }
  // the card has holes: some of its pixels show the wall through the cut-out texels. A pixel
  // of the card's box that shows the wall is one the texture cut out.
  strata::RenderOptions o;
  o.method = strata::Method::opaque;
  o.read_nearest_keys = true;
  strata::Frame f = r.render(o);
  size_t card = 0, wall = 0;
  for (size_t p = 0; p < f.nearest_key.size(); ++p) {
    if (f.nearest_key[p] == ~0ull) continue;
    uint32_t tri = f.primitive_of_key[uint32_t(f.nearest_key[p] & 0xFFFFFFFFu)];
    const int x = int(p % size_t(s.width)), y = int(p / size_t(s.width));
    if (x < 30 || x > 60 || y < 30 || y > 60) continue;  // inside the card's image
    (s.triangle_material[tri] == leaves ? card : wall)++;
  }
  EXPECT_GT(card, 100u) << "leaves are seen";
  EXPECT_GT(wall, 100u) << "the wall shows through the cut-outs, under the opaque method too";
}

}  // namespace
