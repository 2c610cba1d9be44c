// strata — the painter's methods, `sorted` and `convex`: objects back to front by the distance of
// their centre from the eye, each object's fragments blended in that order through the fragment
// lists' draw-order table; `convex` draws each object's back faces before its front faces (the
// two passes that are exact for convex objects).
#include <algorithm>
#include <numeric>

#include "method.hpp"

namespace strata::detail {

namespace {

// The painter's order, front first, as table[2·key id + back_facing] (the fragments' keys carry
// key ids): objects by the distance of their centre from the eye; within an object, later
// triangles (by index: the painter's draw order is the list's) are drawn over earlier ones, and
// with `faces` front faces over back faces.
std::vector<uint64_t> painter_order(const Pipeline& p, bool faces) {
  const Scene& sc = p.scene();
  const auto& centres = p.device_scene().object_centres();
  glm::vec3 eye = p.view_eye();  // a reflected view sorts for its mirrored eye
  std::vector<uint32_t> objects(sc.objects.size());
  std::iota(objects.begin(), objects.end(), 0u);
  std::vector<float> dist(objects.size());
  for (uint32_t i : objects) dist[i] = glm::length(centres[i] - eye);
  std::stable_sort(objects.begin(), objects.end(), [&](uint32_t a, uint32_t b) { return dist[a] < dist[b]; });
  const std::vector<uint32_t>& key_id = p.device_scene().key_ids();
  std::vector<uint64_t> table(size_t(sc.triangle_count()) * 2, ~0ull);
  for (uint32_t rank = 0; rank < objects.size(); ++rank) {
    const Object& obj = sc.objects[objects[rank]];
    for (uint32_t t = obj.first_triangle; t < obj.first_triangle + obj.triangle_count; ++t) {
      uint64_t later_first = 0xFFFFFFFFull - t;
      uint64_t base = faces ? uint64_t(rank) << 33 : uint64_t(rank) << 32;
      size_t k = key_id[t];
      table[2 * k] = base | later_first;                                  // front face
      table[2 * k + 1] = base | (faces ? (1ull << 32) : 0) | later_first;  // back face
    }
  }
  return table;
}

// The painter's order sorts objects; triangles in no object have none (their order would be
// unspecified), so a scene of such triangles only is refused rather than drawn in some order.
void check_painter_scene(const RenderOptions& o, const Scene& sc) {
  if (sc.objects.empty() && sc.triangle_count() > 0)
    throw Error("method " + to_string(o.method) + ": the scene has no objects, and the painter's order sorts objects "
                "(give its triangles an Object)");
}

class Painter final : public RenderingMethod {
 public:
  explicit Painter(bool faces) : faces_(faces) {}

  void render(Pipeline& p, const Pipeline::Geometry& g, const RenderOptions& o, FrameStats& s) override {
    check_painter_scene(o, p.scene());  // checked before the frame too; edits keep objects
    const std::vector<uint64_t> table = painter_order(p, faces_);
    FragmentLists::Order order;
    order.table = &table;
    if (!p.fragment_lists().composite(g, order, o.memory_budget, s))
      throw budget_below_a_tile(o.memory_budget);
  }

 private:
  bool faces_;
};

}  // namespace

MethodEntry sorted_method(bool convex) {
  MethodEntry e;
  e.info = convex ? method_info(Method::convex, "objects sorted, each drawn back faces first, then front faces (exact for convex)")
                  : method_info(Method::sorted, "painter's: objects back to front by centre distance, blended in that order");
  e.check = check_painter_scene;
  e.make = convex ? +[] { return std::unique_ptr<RenderingMethod>(new Painter(true)); }
                  : +[] { return std::unique_ptr<RenderingMethod>(new Painter(false)); };
  return e;
}

}  // namespace strata::detail
