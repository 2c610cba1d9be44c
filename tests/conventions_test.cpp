// What a library user expects of the API's conventions: the version macros agree with the
// library, and Context and Renderer move (the moved-to objects render the same bits, nothing is
// uploaded or rebuilt again, and Renderers outlive the move of their Context).
#include <gtest/gtest.h>

#include <cstdio>
#include <cstring>
#include <string>
#include <type_traits>
#include <utility>
#include <vector>

#include "strata/renderer.hpp"
#include "strata/scene.hpp"
#include "strata/version.hpp"
#include "test_support.hpp"

namespace strata {
namespace {

static_assert(std::is_nothrow_move_constructible_v<Context>);
static_assert(std::is_nothrow_move_assignable_v<Context>);
static_assert(std::is_nothrow_move_constructible_v<Renderer>);
static_assert(std::is_nothrow_move_assignable_v<Renderer>);
static_assert(!std::is_copy_constructible_v<Context> && !std::is_copy_assignable_v<Context>);
static_assert(!std::is_copy_constructible_v<Renderer> && !std::is_copy_assignable_v<Renderer>);
static_assert(STRATA_VERSION_NUMBER == STRATA_VERSION_MAJOR * 10000 + STRATA_VERSION_MINOR * 100 + STRATA_VERSION_PATCH);

RenderOptions small(const std::string& method) { return test::sized(method, 96, 72); }

using test::same_bits;

TEST(Version, MacrosMatchTheLibrary) {
  EXPECT_STREQ(version(), STRATA_VERSION_STRING);
  char expect[64];
  std::snprintf(expect, sizeof expect, "%d.%d.%d", STRATA_VERSION_MAJOR, STRATA_VERSION_MINOR, STRATA_VERSION_PATCH);
  EXPECT_STREQ(version(), expect);
}

TEST(Move, RendererMovesWithItsSceneAndOneTimeWork) {
  Context ctx;
  Renderer a(ctx, default_scene());
  Frame first = a.render(small("abuffer"));
  Renderer b(std::move(a));  // move construction
  Frame moved = b.render(small("abuffer"));
  EXPECT_TRUE(same_bits(first.image, moved.image));
  EXPECT_EQ(moved.stats.program_builds, 0u);
  EXPECT_EQ(moved.stats.scene_upload_bytes, 0u) << "a move must not upload the scene again";

  Scene other = default_scene();
  other.background = {0.25f, 0.5f, 0.75f, 1.0f};
  Renderer c(ctx, other);
  c.render(small("opaque"));
  c = std::move(b);  // move assignment: c's own scene is released, b's taken over
  Frame assigned = c.render(small("abuffer"));
  EXPECT_TRUE(same_bits(first.image, assigned.image));
  EXPECT_EQ(assigned.stats.scene_upload_bytes, 0u);

  std::vector<Renderer> many;  // a container of Renderers relocates them on growth
  for (int i = 0; i < 3; ++i) many.emplace_back(ctx, default_scene());
  for (auto& r : many) EXPECT_TRUE(same_bits(first.image, r.render(small("abuffer")).image));
}

TEST(Move, RenderersOutliveTheMoveOfTheirContext) {
  Context a;
  Renderer r(a, default_scene());
  Frame before = r.render(small("abuffer"));
  std::string device = a.device().name;
  Context b(std::move(a));
  EXPECT_EQ(b.device().name, device);
  Frame after = r.render(small("abuffer"));
  EXPECT_TRUE(same_bits(before.image, after.image));
  EXPECT_EQ(after.stats.program_builds, 0u);

  Context c;
  c = std::move(b);  // c's own device state is released; r uses the state c holds now
  EXPECT_EQ(c.device().name, device);
  EXPECT_TRUE(same_bits(before.image, r.render(small("abuffer")).image));
  Renderer fresh(c, default_scene());
  EXPECT_TRUE(same_bits(before.image, fresh.render(small("abuffer")).image));
}

}  // namespace
}  // namespace strata
