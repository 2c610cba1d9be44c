// strata's opaque rasterization against Mesa llvmpipe drawing the same triangles with the same
// matrix: the nearest primitive per pixel may differ on at most 0.05% of pixels. Differences
// come from llvmpipe's own depth interpolation where two surfaces meet at nearly equal depth,
// and from its fill convention at pixel centres exactly on an edge.
#include <gtest/gtest.h>

#include "gl_baseline.hpp"
#include "reference_raster.hpp"
#include "test_support.hpp"

namespace strata {
namespace {

constexpr double kMaxDifferingFraction = 0.0005;  // at most 0.05 % of pixels may differ from llvmpipe

double differing_fraction(const Scene& scene, size_t* compared) {
  std::string why;
  auto gl = gl::Baseline::create(&why);
  if (!gl) {
    ADD_FAILURE() << "Mesa llvmpipe through EGL is unavailable: " << why;
    return 1.0;
  }
  const int w = scene.width, h = scene.height;
  auto m = view_projection(scene.camera, w, h);
  std::vector<float> pos;
  for (const Vec3& v : scene.positions) pos.insert(pos.end(), {v.x, v.y, v.z});
  std::vector<uint32_t> ids = gl->nearest_ids(pos, m.data(), w, h);

  Renderer r(test::context(), scene);
  RenderOptions o;
  o.read_nearest_keys = true;
  Frame f = r.render(o);
  size_t differ = 0, covered = 0;
  for (size_t p = 0; p < ids.size(); ++p) {
    uint32_t mine = f.nearest_key[p] == ~0ull ? 0xFFFFFFFFu : f.primitive_of_key[uint32_t(f.nearest_key[p])];
    differ += mine != ids[p];
    covered += ids[p] != 0xFFFFFFFFu;
  }
  EXPECT_GT(covered, ids.size() / 4) << "the scene should cover a good part of the image";
  *compared = ids.size();
  return double(differ) / double(ids.size());
}

TEST(GlCoverage, DemoSceneGeometryMatchesLlvmpipe) {
  Scene s = default_scene();
  for (Material& m : s.materials) m.alpha = 1.0f;  // all opaque
  size_t n = 0;
  double frac = differing_fraction(s, &n);
  RecordProperty("differing_fraction", std::to_string(frac));
  EXPECT_LE(frac, kMaxDifferingFraction) << frac * double(n) << " of " << n << " pixels differ";
}

TEST(GlCoverage, RandomIntersectingTrianglesMatchLlvmpipe) {
  Scene s = test::triangle_scene(test::random_triangles(21, 2000), 640, 480);
  s.camera = test::camera_for_random();
  size_t n = 0;
  double frac = differing_fraction(s, &n);
  RecordProperty("differing_fraction", std::to_string(frac));
  EXPECT_LE(frac, kMaxDifferingFraction) << frac * double(n) << " of " << n << " pixels differ";
}

}  // namespace
}  // namespace strata
