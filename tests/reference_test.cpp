// The exact composite against OpenImageIO's ImageBufAlgo::over (premultiplied a + (1 − αa)·b),
// an independent implementation of the operator, on layered images strata rasterized itself.
#include <gtest/gtest.h>

#include <OpenImageIO/imagebuf.h>
#include <OpenImageIO/imagebufalgo.h>

#include "reference_raster.hpp"
#include "strata/error.hpp"
#include "strata/reference.hpp"
#include "test_support.hpp"

namespace strata {
namespace {

// Three overlapping screen-aligned rectangles at different depths, drawn out of depth order.
struct Layer {
  float x0, y0, x1, y1, z;
  Vec3 color;
  float alpha;
};

TEST(ExactComposite, MatchesOiioOverOnLayers) {
  const int w = 64, h = 48;
  const std::vector<Layer> layers = {
      {8, 4, 56, 40, 0.6f, {0.9f, 0.2f, 0.1f}, 0.5f},   // middle
      {0, 10, 40, 48, 0.8f, {0.1f, 0.3f, 0.9f}, 0.7f},  // back
      {20, 0, 64, 30, 0.3f, {0.2f, 0.9f, 0.3f}, 0.4f},  // front
  };
  Scene s;
  s.width = w;
  s.height = h;
  s.background = {0.5f, 0.5f, 0.5f, 1.0f};
  for (size_t i = 0; i < layers.size(); ++i) {
    const Layer& l = layers[i];
    Material m;
    m.model = ShadingModel::Unlit;
    m.color = l.color;
    m.alpha = l.alpha;
    s.materials.push_back(m);
    Vec3 a{l.x0, l.y0, l.z}, b{l.x1, l.y0, l.z}, c{l.x1, l.y1, l.z}, d{l.x0, l.y1, l.z};
    for (Vec3 v : {a, b, c, a, c, d}) s.positions.push_back(v);
    s.triangle_material.insert(s.triangle_material.end(), {uint32_t(i), uint32_t(i)});
  }
  s.normals.assign(s.positions.size(), Vec3{0, 0, 1});
  Renderer r(test::context(), s);
  Image mine = composite_exact(r.fragments(test::with_matrix(ref::pixel_matrix(w, h))), s.background);

  // OIIO: each layer as a premultiplied image, composited front to back with over
  OIIO::ImageSpec spec(w, h, 4, OIIO::TypeDesc::FLOAT);
  auto layer_image = [&](const Layer& l) {
    OIIO::ImageBuf buf(spec);
    OIIO::ImageBufAlgo::zero(buf);
    const float px[4] = {l.color.x * l.alpha, l.color.y * l.alpha, l.color.z * l.alpha, l.alpha};
    // pixel centres inside [x0, x1) × [y0, y1) (the fill rule for axis-aligned edges at integers)
    OIIO::ROI roi(int(l.x0), int(l.x1), int(l.y0), int(l.y1));
    OIIO::ImageBufAlgo::fill(buf, px, roi);
    return buf;
  };
  OIIO::ImageBuf acc(spec);
  const float bg[4] = {0.5f, 0.5f, 0.5f, 1.0f};
  OIIO::ImageBufAlgo::fill(acc, bg);
  std::vector<Layer> back_to_front = layers;
  std::sort(back_to_front.begin(), back_to_front.end(), [](const Layer& a, const Layer& b) { return a.z > b.z; });
  for (const Layer& l : back_to_front) acc = OIIO::ImageBufAlgo::over(layer_image(l), acc);
  Image theirs;
  theirs.width = w;
  theirs.height = h;
  theirs.rgba.resize(size_t(w) * h * 4);
  ASSERT_TRUE(acc.get_pixels(OIIO::ROI(0, w, 0, h, 0, 1, 0, 4), OIIO::TypeDesc::FLOAT, theirs.rgba.data()));
  ImageError e = image_error(mine, theirs);
  // float64 here against OIIO's float32 over: a few ulps of 1.0
  EXPECT_LE(e.max_abs, 1e-6) << "RMSE " << e.rmse;
}

TEST(ExactComposite, ImageErrorMeasures) {
  Image a{2, 1, {0, 0, 0, 1, 1, 1, 1, 1}}, b{2, 1, {0, 0, 0, 1, 1, 1, 1, 0.5f}};
  ImageError e = image_error(a, a);
  EXPECT_EQ(e.rmse, 0.0);
  EXPECT_TRUE(std::isinf(e.psnr_db));
  e = image_error(a, b);
  EXPECT_DOUBLE_EQ(e.max_abs, 0.5);
  EXPECT_DOUBLE_EQ(e.rmse, std::sqrt(0.25 / 8));
  EXPECT_DOUBLE_EQ(e.over_1_255, 0.5);
  Image nan{2, 1, {0, 0, 0, 1, 1, 1, 1, std::nanf("")}};
  EXPECT_TRUE(std::isinf(image_error(nan, a).max_abs)) << "a NaN must count as the worst error";
  Image small{1, 1, {0, 0, 0, 1}};
  EXPECT_THROW(image_error(a, small), Error);
}

}  // namespace
}  // namespace strata
