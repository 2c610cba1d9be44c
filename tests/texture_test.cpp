// Textures (docs/textures.md): the sampler against OpenImageIO (bilinear filtering and wrap modes,
// the sRGB transfer), the mip chain and the level of detail against values worked out here, and
// textured scenes rendered by the methods against the ray tracer — an oblique floor, an
// alpha-tested card under the opaque method, an alpha-blended texture under the exact methods.
#include <gtest/gtest.h>

#include <OpenImageIO/imagebuf.h>
#include <OpenImageIO/imagebufalgo.h>

#include <algorithm>
#include <cmath>
#include <random>

#include "raytrace.hpp"
#include "strata/reference.hpp"
#include "test_support.hpp"
#include "texture.hpp"

namespace strata {
namespace {

using detail::build_texture_pool;
using detail::sample_texture;

Texture random_texture(int w, int h, bool srgb, uint32_t seed, bool opaque = true) {
  std::mt19937 rng(seed);
  Texture t;
  t.name = "random";
  t.width = w;
  t.height = h;
  t.srgb = srgb;
  t.rgba.resize(size_t(w) * size_t(h) * 4);
  for (size_t i = 0; i < t.rgba.size(); ++i) t.rgba[i] = uint8_t(rng() & 0xFF);
  if (opaque)
    for (size_t i = 3; i < t.rgba.size(); i += 4) t.rgba[i] = 255;
  return t;
}

// The same texels as floats in an OIIO image (linear: the 16-bit values as the sampler reads them).
OIIO::ImageBuf as_image_buf(const Texture& t) {
  OIIO::ImageBuf b(OIIO::ImageSpec(t.width, t.height, 4, OIIO::TypeDesc::FLOAT));
  std::vector<float> px(t.rgba.size());
  for (size_t i = 0; i < px.size(); ++i) px[i] = float(detail::linear16(t.rgba[i], false)) * (1.0f / 65535);
  b.set_pixels(OIIO::ROI(0, t.width, 0, t.height, 0, 1, 0, 4), OIIO::TypeDesc::FLOAT, px.data());
  return b;
}

TEST(Texture, BilinearSamplesMatchOpenImageIOForEveryWrapMode) {
  const std::pair<TextureWrap, OIIO::ImageBuf::WrapMode> modes[] = {
      {TextureWrap::Repeat, OIIO::ImageBuf::WrapPeriodic},
      {TextureWrap::ClampToEdge, OIIO::ImageBuf::WrapClamp},
      {TextureWrap::MirroredRepeat, OIIO::ImageBuf::WrapMirror}};
  std::mt19937 rng(7);
  std::uniform_real_distribution<float> coord(-2.3f, 3.1f);
  for (const auto& [mode, oiio_mode] : modes) {
    Texture t = random_texture(7, 5, false, 11, false);
    t.wrap_s = t.wrap_t = mode;
    detail::TexturePool pool = build_texture_pool({t});
    OIIO::ImageBuf ref = as_image_buf(t);
    double worst = 0;
    for (int i = 0; i < 2000; ++i) {
      float s = coord(rng), u = coord(rng);
      glm::vec4 got = sample_texture(pool, 0, s, u, 0, 0, 0, 0);  // magnified: level 0 only
      float want[4];
      ref.interppixel_NDC(s, u, want, oiio_mode);
      for (int c = 0; c < 4; ++c) worst = std::max(worst, double(std::abs(got[c] - want[c])));
    }
    // both are bilinear in float over the same texels; the sums' order differs (a few ulp)
    EXPECT_LT(worst, 2e-6) << "wrap mode " << int(mode);
  }
}

// Every stored level has a border a texel wide (shared.h): what the side's wrap reads past each
// edge. Checked word for word on every level, for every pair of wrap modes, on odd sides down to 1.
TEST(Texture, StoredBordersHoldWhatTheWrapReadsPastEachEdge) {
  const TextureWrap modes[] = {TextureWrap::Repeat, TextureWrap::ClampToEdge, TextureWrap::MirroredRepeat};
  // OpenGL's wrap of a texel index i on a side of n (repeat: modulo; clamp and mirror: the edge)
  auto wrapped = [](int i, int n, TextureWrap m) {
    return m == TextureWrap::Repeat ? (i % n + n) % n : std::clamp(i, 0, n - 1);
  };
  for (TextureWrap ms : modes)
    for (TextureWrap mt : modes) {
      Texture t = random_texture(5, 3, false, 3, false);
      t.wrap_s = ms;
      t.wrap_t = mt;
      detail::TexturePool pool = build_texture_pool({t});
      const StTexture& r = pool.textures[0];
      ASSERT_EQ(r.levels, 3u);  // 5×3, 2×1, 1×1
      for (uint32_t l = 0; l < r.levels; ++l) {
        const int w = std::max(5 >> l, 1), h = std::max(3 >> l, 1);
        for (int y = -1; y <= h; ++y)
          for (int x = -1; x <= w; ++x) {
            size_t at = detail::texel_word(r, l, x, y), from = detail::texel_word(r, l, wrapped(x, w, ms), wrapped(y, h, mt));
            EXPECT_EQ(pool.texels[at], pool.texels[from]) << l << " " << x << " " << y;
            EXPECT_EQ(pool.texels[at + 1], pool.texels[from + 1]) << l << " " << x << " " << y;
          }
        // the level's block ends where the next begins
        if (l + 1 < r.levels) EXPECT_EQ(r.offset[l + 1], r.offset[l] + uint32_t((w + 2) * (h + 2)));
      }
      EXPECT_EQ(pool.texels.size(), size_t(2 * (7 * 5 + 4 * 3 + 3 * 3)));
    }
}

TEST(Texture, SrgbDecodingOnUploadMatchesOpenImageIO) {
  OIIO::ImageBuf enc(OIIO::ImageSpec(256, 1, 3, OIIO::TypeDesc::FLOAT));
  for (int i = 0; i < 256; ++i) {
    float v[3] = {float(i / 255.0), float(i / 255.0), float(i / 255.0)};
    enc.setpixel(i, 0, v);
  }
  OIIO::ImageBuf lin = OIIO::ImageBufAlgo::colorconvert(enc, "sRGB", "linear");
  ASSERT_FALSE(lin.has_error()) << lin.geterror();
  double worst = 0;
  for (int i = 0; i < 256; ++i)
    worst = std::max(worst, std::abs(detail::linear16(uint8_t(i), true) / 65535.0 - lin.getchannel(i, 0, 0, 0)));
  // the same curve: half a 16-bit step of rounding, and OIIO's float pow (6e-6 measured)
  EXPECT_LT(worst, 0.5 / 65535 + 1e-5);
  EXPECT_EQ(detail::linear16(0, true), 0);
  EXPECT_EQ(detail::linear16(255, true), 65535);
  EXPECT_EQ(detail::linear16(128, false), 128 * 257);
}

// The mean of level 0's texels over [x0, x1) × [y0, y1), in linear light (an opaque, linear texture).
double block_mean(const Texture& t, int x0, int y0, int x1, int y1, int c) {
  double sum = 0;
  for (int y = y0; y < y1; ++y)
    for (int x = x0; x < x1; ++x) sum += t.rgba[(size_t(y) * size_t(t.width) + size_t(x)) * 4 + size_t(c)] / 255.0;
  return sum / ((x1 - x0) * (y1 - y0));
}

TEST(Texture, TheLevelOfDetailFollowsTheDerivatives) {
  Texture t = random_texture(16, 16, false, 3);
  detail::TexturePool pool = build_texture_pool({t});
  ASSERT_EQ(pool.textures[0].levels, 5u);  // 16, 8, 4, 2, 1
  // level 2 texel (1, 2) is the mean of level 0's 4×4 block at (4, 8), rounded to a byte
  const float s = (1 + 0.5f) / 4, u = (2 + 0.5f) / 4;
  // derivatives of 4 texels a pixel: ρ = 4, λ = 2 (log2 exact to 1e-6: no other level mixed in)
  glm::vec4 l2 = sample_texture(pool, 0, s, u, 4.0f / 16, 0, 0, 4.0f / 16);
  for (int c = 0; c < 3; ++c)
    EXPECT_NEAR(l2[c], block_mean(t, 4, 8, 8, 12, c), 1e-5) << c;  // 16-bit rounding: 7.6e-6
  // anisotropic: ρ is the longer derivative
  glm::vec4 l2b = sample_texture(pool, 0, s, u, 1.0f / 16, 0, 0, 4.0f / 16);
  for (int c = 0; c < 3; ++c) EXPECT_NEAR(l2b[c], l2[c], 1e-5) << c;
  // λ = 1.5: halfway between the bilinear samples of levels 1 and 2 at the same point
  const float r = std::pow(2.0f, 1.5f) / 16;
  glm::vec4 mid = sample_texture(pool, 0, s, u, r, 0, 0, 0);
  // ... each of them a plain one-level sample at λ = 1 and λ = 2
  glm::vec4 l1 = sample_texture(pool, 0, s, u, 2.0f / 16, 0, 0, 0);
  for (int c = 0; c < 3; ++c) EXPECT_NEAR(mid[c], 0.5f * (l1[c] + l2[c]), 1e-5) << c;
  // a level-1 sample is itself a box mean: at level 1's texel centre (2, 5) it is block (4, 10)
  glm::vec4 c1 = sample_texture(pool, 0, 2.5f / 8, 5.5f / 8, 2.0f / 16, 0, 0, 0);
  for (int c = 0; c < 3; ++c)
    EXPECT_NEAR(c1[c], block_mean(t, 4, 10, 6, 12, c), 1e-5) << c;
  // beyond the chain: the 1×1 level, the mean of everything
  glm::vec4 top = sample_texture(pool, 0, 0.3f, 0.6f, 1000.0f, 0, 0, 0);
  for (int c = 0; c < 3; ++c) EXPECT_NEAR(top[c], block_mean(t, 0, 0, 16, 16, c), 1e-5);
  // non-finite inputs give finite texels
  glm::vec4 bad = sample_texture(pool, 0, NAN, INFINITY, NAN, INFINITY, -INFINITY, NAN);
  for (int c = 0; c < 4; ++c) EXPECT_TRUE(std::isfinite(bad[c])) << c;
}

TEST(Texture, OddSidedLevelsKeepTheMean) {
  Texture t = random_texture(5, 3, false, 9);
  detail::TexturePool pool = build_texture_pool({t});
  const StTexture& r = pool.textures[0];
  ASSERT_EQ(r.levels, 3u);  // 5×3, 2×1, 1×1
  for (int c = 0; c < 3; ++c) {
    auto value = [&](uint32_t level, size_t i) {
      uint32_t word = pool.texels[detail::texel_word(r, level, int(i), 0) + size_t(c / 2)];  // row 0
      return double((word >> (16 * (c % 2))) & 0xFFFF) / 65535;
    };
    // each level-1 texel covers 2.5 × 3 texels: its mean, the middle column split between them
    double left = 0, right = 0;
    for (int y = 0; y < 3; ++y)
      for (int x = 0; x < 5; ++x) {
        double v = t.rgba[(size_t(y) * 5 + size_t(x)) * 4 + size_t(c)] / 255.0;
        double wl = x < 2 ? 1 : x == 2 ? 0.5 : 0, wr = x > 2 ? 1 : x == 2 ? 0.5 : 0;
        left += wl * v / 7.5;
        right += wr * v / 7.5;
      }
    EXPECT_NEAR(value(1, 0), left, 0.5 / 65535 + 1e-9) << c;
    EXPECT_NEAR(value(1, 1), right, 0.5 / 65535 + 1e-9) << c;
    EXPECT_NEAR(value(2, 0), block_mean(t, 0, 0, 5, 3, c), 0.5 / 65535 + 1e-9) << c;
  }
}

TEST(Texture, MipLevelsAverageColourByCoverage) {
  // a 2×1 texture: opaque red beside transparent green; level 1 is red at half alpha, not brown
  Texture t;
  t.width = 2;
  t.height = 1;
  t.srgb = true;
  t.rgba = {255, 0, 0, 255, 0, 255, 0, 0};
  detail::TexturePool pool = build_texture_pool({t});
  size_t w = detail::texel_word(pool.textures[0], 1, 0, 0);
  EXPECT_EQ(pool.texels[w] & 0xFFFF, 65535u);   // red
  EXPECT_EQ(pool.texels[w] >> 16, 0u);          // green
  EXPECT_EQ(pool.texels[w + 1] >> 16, 32768u);  // alpha 0.5 rounds to 32768/65535
}

// A 4×4 floor in the XZ plane (y = 0) textured `repeat` times along each side, seen obliquely so
// that the level of detail runs from magnified at the front to minified at the back.
Scene textured_floor(Texture tex, int repeat, float alpha = 1.0f, float cutoff = -1.0f) {
  Scene s = parse_scene(R"({"camera":{"eye":[0,0.7,2.3],"target":[0,0,-1],"fov_y_deg":50,"near":0.1,"far":20},
    "image":{"width":96,"height":64,"background":[0.1,0.2,0.3,1]},
    "objects":[{"name":"floor","primitive":{"type":"plane","size":4,"segments":2},
                "material":{"model":"unlit","color":[1,1,1]}}]})",
                        "textured-floor", ".");
  s.textures.push_back(std::move(tex));
  s.materials[0].texture = 0;
  s.materials[0].alpha = alpha;
  s.materials[0].alpha_cutoff = cutoff;
  s.uvs.clear();  // the plane's own coordinates, `repeat` times over
  for (const Vec3& p : s.positions) s.uvs.push_back({(p.x + 2) / 4 * float(repeat), (p.z + 2) / 4 * float(repeat)});
  return s;
}

Image traced(const Scene& s) { return detail::RayTracer(s).render(s.camera, s.width, s.height, {}); }

Image rendered(const Scene& s, Method m) {
  Renderer r(test::context(), s);
  RenderOptions o;
  o.method = m;
  return r.render(o).image;
}

double channel_spread(const Image& im) {
  double lo = 1e9, hi = -1e9;
  for (size_t i = 0; i < im.rgba.size(); i += 4) {
    lo = std::min(lo, double(im.rgba[i]));
    hi = std::max(hi, double(im.rgba[i]));
  }
  return hi - lo;
}

TEST(Texture, AnObliqueTexturedFloorMatchesTheRayTracer) {
  Scene s = textured_floor(random_texture(32, 32, true, 5), 3);
  Image want = traced(s);
  ASSERT_GT(channel_spread(want), 0.3) << "the texture shows";
  for (Method m : {Method::opaque, Method::abuffer, Method::peel}) {
    Image got = rendered(s, m);
    ImageError e = image_error(got, want);
    RecordProperty("floor_" + to_string(m) + "_over_1_255", std::to_string(e.over_1_255));
    RecordProperty("floor_" + to_string(m) + "_rmse", std::to_string(e.rmse));
    // the rasterizer's derivatives are analytic in float, the ray tracer's central differences
    // in double: levels of detail agree to ~1e-4, texels to a few 1e-4 (measured: no pixel off
    // by more than 1/255); a wrong derivative (4× along x) gives 42% of pixels off
    EXPECT_LT(e.over_1_255, 0.002) << to_string(m);
    EXPECT_LT(e.rmse, 2e-3) << to_string(m);
  }
}

TEST(Texture, WrapModesShowInTheImage) {
  Texture t = random_texture(8, 8, true, 21);
  Scene rep = textured_floor(t, 3);
  t.wrap_s = t.wrap_t = TextureWrap::ClampToEdge;
  Scene clamp = textured_floor(t, 3);
  Image a = rendered(rep, Method::opaque), b = rendered(clamp, Method::opaque);
  EXPECT_GT(image_error(a, b).over_1_255, 0.3) << "repeat and clamp differ beyond the first tile";
  EXPECT_LT(image_error(b, traced(clamp)).over_1_255, 0.002);
}

TEST(Texture, AnAlphaTestedCardCutsHolesUnderTheOpaqueMethod) {
  // left half of the texture cut out (alpha 0), right half opaque; a red quad below the floor
  // shows through the holes only
  Texture t = random_texture(16, 16, true, 2);
  for (int y = 0; y < 16; ++y)
    for (int x = 0; x < 16; ++x) t.rgba[(size_t(y) * 16 + size_t(x)) * 4 + 3] = x < 8 ? 0 : 255;
  t.wrap_s = t.wrap_t = TextureWrap::ClampToEdge;
  Scene s = textured_floor(t, 1, 1.0f, 0.5f);
  Scene under = parse_scene(R"({"objects":[{"primitive":{"type":"plane","size":4},"transform":{"translate":[0,-0.3,0]},
                                 "material":{"model":"unlit","color":[1,0,0]}}]})",
                            "under", ".");
  const uint32_t base = s.triangle_count();
  for (size_t i = 0; i < under.positions.size(); ++i) {
    s.positions.push_back(under.positions[i]);
    s.normals.push_back(under.normals[i]);
    s.uvs.push_back({0, 0});
  }
  s.materials.push_back(under.materials[0]);
  for (uint32_t k = 0; k < under.triangle_count(); ++k) s.triangle_material.push_back(uint32_t(s.materials.size() - 1));
  s.objects.push_back({"under", base, under.triangle_count()});
  Image want = traced(s);
  for (Method m : {Method::opaque, Method::abuffer, Method::stipple, Method::peel}) {
    Image got = rendered(s, m);
    ImageError e = image_error(got, want);
    RecordProperty("card_" + to_string(m) + "_over_1_255", std::to_string(e.over_1_255));
    // the cut's edge is where texel alpha crosses 0.5 between the two columns: a pixel whose
    // sample lands within ~1e-4 texel of it may go either way in the two renderers
    EXPECT_LT(e.over_1_255, 0.005) << to_string(m);
    // the floor's left half at the image's bottom-left shows the red quad through the holes
    const float* p = &got.rgba[(size_t(60) * size_t(got.width) + 10) * 4];
    EXPECT_GT(p[0], 0.99f) << to_string(m);
    EXPECT_LT(p[1], 0.01f) << to_string(m);
  }
}

TEST(Texture, AlphaBlendedTexelsCompositeInEveryExactMethod) {
  Texture t = random_texture(16, 16, true, 4, false);  // random alpha per texel
  Scene s = textured_floor(t, 2, 0.8f);
  Image want = traced(s);
  for (Method m : {Method::abuffer, Method::peel, Method::sorted, Method::dual_peel}) {
    ImageError e = image_error(rendered(s, m), want);
    RecordProperty("blend_" + to_string(m) + "_over_1_255", std::to_string(e.over_1_255));
    EXPECT_LT(e.over_1_255, 0.002) << to_string(m);
    EXPECT_LT(e.rmse, 2e-3) << to_string(m);
  }
}

TEST(Texture, MemoryIsReportedAndBudgeted) {
  Scene s = textured_floor(random_texture(64, 32, true, 1), 1);
  Renderer r(test::context(), s);
  RenderOptions o;
  o.method = Method::abuffer;
  Frame f = r.render(o);
  // 64×32 + 32×16 + 16×8 + 8×4 + 4×2 + 2×1 + 1×1 texels, each level with its border (a texel
  // each side: (w + 2)·(h + 2)), 8 bytes each, one 80-byte record, and the texture coordinates
  // (8 bytes a vertex)
  EXPECT_EQ(f.stats.texture_bytes,
            (66u * 34 + 34 * 18 + 18 * 10 + 10 * 6 + 6 * 4 + 4 * 3 + 3 * 3) * 8 + 80 + s.uvs.size() * 8);
  o.memory_budget = 4096;
  EXPECT_THROW(r.render(o), Error);
}

TEST(Texture, BadTexturesAreRefused) {
  Scene s = textured_floor(random_texture(4, 4, true, 1), 1);
  s.materials[0].texture = 1;
  EXPECT_THROW(validate(s), Error);
  s.materials[0].texture = 0;
  s.textures[0].rgba.pop_back();
  EXPECT_THROW(validate(s), Error);
  s = textured_floor(random_texture(4, 4, true, 1), 1);
  s.uvs.pop_back();
  EXPECT_THROW(validate(s), Error);
  s = textured_floor(random_texture(4, 4, true, 1), 1);
  s.uvs[0].x = NAN;
  EXPECT_THROW(validate(s), Error);
  s = textured_floor(random_texture(4, 4, true, 1), 1);
  s.materials[0].alpha_cutoff = 1.5f;
  EXPECT_THROW(validate(s), Error);
}

}  // namespace
}  // namespace strata
