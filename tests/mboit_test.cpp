// mboit, moment-based order-independent transparency: its error against the exact composite on
// the scenes the transparency tests use, 8 power moments against 4 on a deep stack, the cases the
// paper names as its failures (high alpha, deep stacks, close depths) measured and bounded, and
// degenerate input (one fragment, alpha 0 and 1, every fragment at one depth) that must never give
// a NaN. Bits across thread counts and row widths: determinism_test.cpp.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <string>
#include <vector>

#include "strata/error.hpp"
#include "strata/reference.hpp"
#include "test_support.hpp"

namespace strata {
namespace {

Image render_mboit(Renderer& r, MomentSet moments, float overestimation = 0.25f, float bias = 0.0f) {
  RenderOptions o;
  o.method = Method::mboit;
  o.moments = moments;
  o.mboit_overestimation = overestimation;
  o.mboit_bias = bias;
  return r.render(o).image;
}

Image exact_of(Renderer& r, const Scene& s) { return composite_exact(r.fragments({}), s.background); }

// Every value finite, alpha in [0, 1], colour in [0, 1] (unlit colours ≤ 1).
void expect_finite_in_range(const Image& img, const std::string& what) {
  for (size_t i = 0; i < img.rgba.size(); ++i) {
    ASSERT_TRUE(std::isfinite(img.rgba[i])) << what << " at " << i;
    ASSERT_GE(img.rgba[i], -1e-6f) << what;
    ASSERT_LE(img.rgba[i], 1.0f + 1e-5f) << what;
  }
}

// Full-screen quads stacked along z from 0.5 (front) back by `spacing`, one per alpha (front
// first), their colours cycling red, green, blue, white; over black.
Scene stack(const std::vector<float>& alphas, float spacing, int size = 32) {
  std::string objects;
  const char* colours[] = {"[1,0,0]", "[0,1,0]", "[0,0,1]", "[1,1,1]"};
  for (size_t i = 0; i < alphas.size(); ++i) {
    objects += std::string(i ? "," : "") + R"({"primitive":{"type":"quad","size":[4,4]},"transform":{"translate":[0,0,)" +
               std::to_string(0.5f - spacing * float(i)) + R"(]},"material":{"model":"unlit","color":)" + colours[i % 4] +
               R"(,"alpha":)" + std::to_string(alphas[i]) + "}}";
  }
  return parse_scene(R"({"camera":{"eye":[0,0,3],"target":[0,0,0],"fov_y_deg":40,"near":0.5,"far":10},
      "image":{"width":)" + std::to_string(size) + R"(,"height":)" + std::to_string(size) +
                         R"(,"background":[0,0,0,1]}, "lights": [], "objects":[)" + objects + "]}",
                     "mboit", ".");
}
Scene stack(int n, float alpha, float spacing, int size = 32) {
  return stack(std::vector<float>(size_t(n), alpha), spacing, size);
}

const MomentSet kSets[] = {MomentSet::power4, MomentSet::power8, MomentSet::trig3};

// Random intersecting triangles (alpha 0.2–0.8, 40 coplanar duplicates), the scenes the exact
// methods are checked on. The tolerance is what the method is, not rounding: the moments know
// the depths only through a few numbers, the reconstruction puts each fragment's share of the
// absorbance between two bounds, and where surfaces are close in depth (intersection lines, the
// duplicates) it cannot order them. Measured on seeds 1–2: RMSE 0.035–0.043 (4), 0.031–0.034
// (8), 0.030–0.035 (trig3), against wboit's 0.070; max_abs up to 0.30.
TEST(Mboit, ErrorAgainstTheExactCompositeOnRandomTriangles) {
  double worst_max[3] = {}, worst_rmse[3] = {};
  for (uint32_t seed : {1u, 2u, 3u}) {
    Scene s = test::transparent_triangles(seed, 250, 40);
    Renderer r(test::context(), s);
    Image exact = exact_of(r, s);
    for (int k = 0; k < 3; ++k) {
      Image m = render_mboit(r, kSets[k]);
      expect_finite_in_range(m, "mboit " + to_string(kSets[k]));
      ImageError e = image_error(m, exact);
      worst_max[k] = std::max(worst_max[k], e.max_abs);
      worst_rmse[k] = std::max(worst_rmse[k], e.rmse);
    }
  }
  for (int k = 0; k < 3; ++k) {
    const std::string n = to_string(kSets[k]);
    RecordProperty("random_triangles_max_abs_" + n, std::to_string(worst_max[k]));
    RecordProperty("random_triangles_rmse_" + n, std::to_string(worst_rmse[k]));
    EXPECT_LT(worst_max[k], 0.4) << n;
    EXPECT_LT(worst_rmse[k], 0.05) << n;
  }
  // and better than the depth-weighted average on the same scenes
  Scene s = test::transparent_triangles(1, 250, 40);
  Renderer r(test::context(), s);
  Image exact = exact_of(r, s);
  RenderOptions w;
  w.method = Method::wboit;
  const double wboit_rmse = image_error(r.render(w).image, exact).rmse;
  RecordProperty("random_triangles_rmse_wboit", std::to_string(wboit_rmse));
  EXPECT_LT(image_error(render_mboit(r, MomentSet::power4), exact).rmse, wboit_rmse);
}

// Two stacked quads, red over green, as the wboit and wavg tests use: where the average lets the
// back surface through at high alpha (wboit is off by 0.36 at 0.95), two fragments' moments give
// their two depths back, and only the bias moves them: within 10⁻³ of the exact blend (measured:
// < 10⁻⁴ at every alpha).
TEST(Mboit, TwoQuadsAgainstTheExactComposite) {
  for (auto [alpha, bound] : {std::pair{0.2f, 1e-3}, std::pair{0.5f, 1e-3}, std::pair{0.95f, 1e-3}}) {
    Scene s = stack(2, alpha, 0.5f);
    Renderer r(test::context(), s);
    Image exact = exact_of(r, s);
    for (MomentSet m : kSets) {
      Image img = render_mboit(r, m);
      expect_finite_in_range(img, "mboit");
      const double e = image_error(img, exact).max_abs;
      RecordProperty("two_quads_alpha_" + std::to_string(alpha) + "_" + to_string(m), std::to_string(e));
      EXPECT_LT(e, bound) << to_string(m) << " alpha " << alpha;
    }
  }
}

// A deep stack: 16 quads of alpha 0.3 in four colours. Eight power moments resolve the stack's
// depth distribution better than four (measured max_abs 0.038 against 0.053; wboit 0.125).
TEST(Mboit, EightPowerMomentsBeatFourOnADeepStack) {
  Scene s = stack(16, 0.3f, 0.15f);
  Renderer r(test::context(), s);
  Image exact = exact_of(r, s);
  const double e4 = image_error(render_mboit(r, MomentSet::power4), exact).max_abs;
  const double e8 = image_error(render_mboit(r, MomentSet::power8), exact).max_abs;
  RecordProperty("deep_stack_16_max_abs_4", std::to_string(e4));
  RecordProperty("deep_stack_16_max_abs_8", std::to_string(e8));
  EXPECT_LT(e8, e4);
}

// Where it fails, measured: high alpha over a deep stack (the absorbance of the front surfaces
// dominates b0, and exp(−b0·F) magnifies every error in F), deep stacks, and surfaces so close
// that their warped depths are within float32's reach of each other. Bounded, never NaN.
// Measured max_abs (4 / 8 / trig3): 8 quads of alpha 0.9, 0.135 / 0.073 / 0.060 (wboit 0.42);
// 32 of alpha 0.5, 0.145 / 0.106 / 0.104 (wboit 0.28); 8 within 10⁻⁴ of each other, 0.28 / 0.24
// / 0.20 (wboit 0.30: no order to find).
TEST(Mboit, FailureCasesAreBoundedAndFinite) {
  struct Case {
    const char* name;
    int n;
    float alpha, spacing, bound;
  };
  for (const Case& c : {Case{"high-alpha-8", 8, 0.9f, 0.2f, 0.2f}, Case{"deep-32", 32, 0.5f, 0.06f, 0.2f},
                        Case{"close-depths-8", 8, 0.5f, 1e-4f, 0.35f}}) {
    Scene s = stack(c.n, c.alpha, c.spacing);
    Renderer r(test::context(), s);
    Image exact = exact_of(r, s);
    for (MomentSet m : kSets) {
      Image img = render_mboit(r, m);
      expect_finite_in_range(img, std::string(c.name) + " " + to_string(m));
      const double e = image_error(img, exact).max_abs;
      RecordProperty(std::string(c.name) + "_max_abs_" + to_string(m), std::to_string(e));
      EXPECT_LT(e, c.bound) << c.name << " " << to_string(m);
    }
  }
}

// Degenerate input: one fragment is exact (its own transmittance cancels in the resolve); alpha 0
// leaves the background's bits; alpha 1 gives a finite absorbance; a coplanar stack (one depth for
// every fragment) makes the moments a single point, the matrix singular but for the bias.
TEST(Mboit, DegenerateInputNeverGivesNaN) {
  for (MomentSet m : kSets) {
    const std::string n = to_string(m);
    {
      Scene s = stack(1, 0.6f, 0);
      Renderer r(test::context(), s);
      Image img = render_mboit(r, m);
      expect_finite_in_range(img, "one fragment " + n);
      EXPECT_LT(image_error(img, exact_of(r, s)).max_abs, 1e-5) << "one fragment is exact: " << n;
    }
    {
      // fragments of alpha 0 in front of and behind one of 0.6: no absorbance, no weight, the
      // same bits as the visible quad alone (at its depth)
      Scene s = stack({0.0f, 0.0f, 0.6f, 0.0f}, 0.3f), alone = stack({0.0f, 0.0f, 0.6f}, 0.3f);
      Renderer r(test::context(), s), ra(test::context(), alone);
      Image img = render_mboit(r, m);
      expect_finite_in_range(img, "alpha 0 " + n);
      EXPECT_TRUE(test::same_bits(img, render_mboit(ra, m))) << n;
      EXPECT_LT(image_error(img, exact_of(r, s)).max_abs, 1e-5) << "alpha 0 around one fragment: " << n;
    }
    {
      Scene s = stack(3, 1.0f, 0.3f);  // opaque: the front red must win
      Renderer r(test::context(), s);
      Image img = render_mboit(r, m);
      expect_finite_in_range(img, "alpha 1 " + n);
      const double e = image_error(img, exact_of(r, s)).max_abs;
      RecordProperty("opaque_stack_3_max_abs_" + n, std::to_string(e));
      EXPECT_LT(e, 0.3) << "alpha 1: " << n;
      const float* c = &img.rgba[(16 * 32 + 16) * 4];
      EXPECT_GT(c[0], c[1]) << "the front surface dominates: " << n;
    }
    for (float alpha : {0.3f, 0.9f, 1.0f}) {
      Scene s = stack(6, alpha, 0.0f);  // six coplanar quads
      Renderer r(test::context(), s);
      Image img = render_mboit(r, m);
      expect_finite_in_range(img, "coplanar " + n);
      const double e = image_error(img, exact_of(r, s)).max_abs;
      RecordProperty("coplanar_6_alpha_" + std::to_string(alpha) + "_max_abs_" + n, std::to_string(e));
      // one depth: the moments cannot order them; the alpha is still exact (1 − e^{−b0})
      const float* c = &img.rgba[(16 * 32 + 16) * 4];
      EXPECT_NEAR(c[3], 1.0, 1e-5);
    }
  }
  // the extreme options: no bias (the set's default), the largest, and η at both ends
  Scene s = stack(8, 0.7f, 0.01f);
  Renderer r(test::context(), s);
  for (MomentSet m : kSets)
    for (float eta : {0.0f, 1.0f})
      for (float bias : {0.0f, 1.0f}) expect_finite_in_range(render_mboit(r, m, eta, bias), "options");
}

// The overestimation η moves the result between the lower bound on the absorbance in front of a
// fragment (η = 0) and the upper (η = 1); the paper's 0.25 is better than both (measured on 16
// quads: max_abs 0.106 at η = 0, 0.053 at 0.25, 0.124 at 1).
TEST(Mboit, OverestimationMovesBetweenTheBounds) {
  Scene s = stack(16, 0.3f, 0.15f);
  Renderer r(test::context(), s);
  Image exact = exact_of(r, s);
  double e[3];
  int i = 0;
  for (float eta : {0.0f, 0.25f, 1.0f}) e[i++] = image_error(render_mboit(r, MomentSet::power4, eta), exact).max_abs;
  RecordProperty("stack_16_max_abs_eta_0", std::to_string(e[0]));
  RecordProperty("stack_16_max_abs_eta_0.25", std::to_string(e[1]));
  RecordProperty("stack_16_max_abs_eta_1", std::to_string(e[2]));
  EXPECT_LT(e[1], std::min(e[0], e[2])) << "the paper's 0.25 is better than either bound";
}

TEST(Mboit, RefusesOptionsOutOfRange) {
  Scene s = stack(1, 0.5f, 0);
  Renderer r(test::context(), s);
  RenderOptions o;
  o.method = Method::mboit;
  o.mboit_overestimation = 1.5f;
  EXPECT_THROW(r.render(o), Error);
  o.mboit_overestimation = NAN;
  EXPECT_THROW(r.render(o), Error);
  o.mboit_overestimation = 0.25f;
  o.mboit_bias = -1e-3f;
  EXPECT_THROW(r.render(o), Error);
  o.moments = MomentSet(7);
  o.mboit_bias = 0;
  EXPECT_THROW(r.render(o), Error);
  EXPECT_EQ(parse_moment_set("trig3"), MomentSet::trig3);
  EXPECT_EQ(to_string(MomentSet::power8), "8");
  EXPECT_THROW(parse_moment_set("6"), Error);
}

// The numbers docs/methods.md quotes: every moment set, bias and overestimation against the
// exact composite, beside wboit (run with --gtest_also_run_disabled_tests).
TEST(Mboit, DISABLED_Survey) {
  auto report = [](const std::string& scene, Renderer& r, const Image& exact) {
    RenderOptions w;
    w.method = Method::wboit;
    ImageError e = image_error(r.render(w).image, exact);
    std::printf("%-26s wboit              rmse %.5f max %.4f\n", scene.c_str(), e.rmse, e.max_abs);
    for (MomentSet m : kSets)
      for (float bias : {0.0f, 5e-6f, 5e-5f, 5e-4f})
        for (float eta : {0.25f}) {
          ImageError x = image_error(render_mboit(r, m, eta, bias), exact);
          std::printf("%-26s mboit %-5s b %.0e e %.2f rmse %.5f max %.4f\n", scene.c_str(), to_string(m).c_str(),
                      double(bias), double(eta), x.rmse, x.max_abs);
        }
  };
  for (uint32_t seed : {1u, 2u}) {
    for (int duplicates : {40, 0}) {
      Scene s = test::transparent_triangles(seed, 250, duplicates);
      Renderer r(test::context(), s);
      report("random-" + std::to_string(seed) + "-dup" + std::to_string(duplicates), r, exact_of(r, s));
    }
  }
  struct C {
    const char* name;
    int n;
    float alpha, spacing;
  };
  for (const C& c : {C{"stack-2-0.5", 2, 0.5f, 0.5f}, C{"stack-2-0.95", 2, 0.95f, 0.5f}, C{"stack-16-0.3", 16, 0.3f, 0.15f},
                     C{"stack-8-0.9", 8, 0.9f, 0.2f}, C{"stack-32-0.5", 32, 0.5f, 0.06f},
                     C{"close-8-0.5", 8, 0.5f, 1e-4f}}) {
    Scene s = stack(c.n, c.alpha, c.spacing);
    Renderer r(test::context(), s);
    report(c.name, r, exact_of(r, s));
  }
}

}  // namespace
}  // namespace strata
