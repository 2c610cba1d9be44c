// strata — bsp, the object-space method: a BSP tree of the scene's triangles (host/bsp_tree.cpp,
// built once per scene), whose pieces are blended in its back-to-front order for the eye (the
// traversal is per-view host work inside the frame). The original triangles are rasterized and
// each fragment is classified into its piece (kernels/methods/bsp.cl), so the coverage is
// exactly the scene's and only the order comes from the tree. Where a triangle was split by a
// node's plane, the fragment goes to the near side iff its key is below the key, at that pixel,
// of the triangle kept at the node that covers it, so the order agrees with the key's wherever
// both have fragments; the near side is the eye's, as in the traversal.
#include "../bsp_tree.hpp"
#include "method.hpp"

namespace strata::detail {

static_assert(sizeof(StBspDecision) == 32, "StBspDecision must match its OpenCL C layout");

namespace {

class Bsp final : public RenderingMethod {
 public:
  bool prepare(Pipeline& p) override {
    if (tree_) return false;
    tree_ = std::make_unique<BspTree>(BspTree::build(p.scene()));
    std::vector<StBspDecision> decisions;
    decisions.reserve(tree_->decisions().size());
    for (const BspDecision& d : tree_->decisions()) {
      StBspDecision dd{};
      dd.first_candidate = d.first_candidate;
      dd.candidate_count = d.candidate_count;
      dd.node = d.node;
      dd.front = d.front;
      dd.back = d.back;
      dd.d0 = float(d.distance[0]);
      dd.du = float(d.distance[1] - d.distance[0]);
      dd.dv = float(d.distance[2] - d.distance[0]);
      decisions.push_back(dd);
    }
    DeviceScene& ds = p.device_scene();
    root_ = ds.upload_static(tree_->source_root(), "bsp source roots");
    decisions_ = ds.upload_static(decisions, "bsp decisions");
    candidates_ = ds.upload_static(tree_->candidates(), "bsp decision candidates");
    return true;
  }

  void geometry_changed() override { tree_.reset(); }  // the tree's planes are the triangles'
  bool reads_planes() const override { return true; }  // a straddling fragment's barycentrics

  void render(Pipeline& p, const Pipeline::Geometry& g, const RenderOptions& o, FrameStats& s) override {
    if (!tree_) throw Error("internal: the bsp method renders before its tree is built", ErrorKind::Internal);
    const BspTree& tree = *tree_;
    const glm::vec3 eye = p.view_eye();  // a reflected view traverses for its mirrored eye
    std::vector<uint32_t> back_to_front;
    tree.back_to_front(eye, back_to_front);
    // A node's own pieces are coplanar: they share its place in the order, and where they overlap
    // the composite ranks them by the key (equal depths: the lower key id in front).
    std::vector<uint32_t> node_of(tree.triangle_count());
    std::vector<uint8_t> eye_front(tree.nodes().size());
    for (uint32_t i = 0; i < tree.nodes().size(); ++i) {
      const BspNode& nd = tree.nodes()[i];
      for (uint32_t t = nd.first_triangle; t < nd.first_triangle + nd.triangle_count; ++t) node_of[t] = i;
      eye_front[i] = tree.eye_in_front(i, eye) ? 1 : 0;
    }
    std::vector<uint64_t> table(tree.triangle_count());
    uint64_t groups = 0;
    for (size_t k = 0; k < back_to_front.size(); ++k)
      groups += k == 0 || node_of[back_to_front[k]] != node_of[back_to_front[k - 1]];
    uint64_t group = groups;
    for (size_t k = 0; k < back_to_front.size(); ++k) {
      uint32_t piece = back_to_front[k];
      group -= k == 0 || node_of[piece] != node_of[back_to_front[k - 1]];
      table[piece] = group;
    }
    FragmentLists::Pieces pieces{&root_, &decisions_, &candidates_, &eye_front};
    FragmentLists::Order order{&table, &pieces};
    if (!p.fragment_lists().composite(g, order, o.memory_budget, s))
      throw budget_below_a_tile(o.memory_budget);
    const BspStats& st = tree.stats();
    s.bsp_build_ms = st.build_ms;
    s.bsp_nodes = st.nodes;
    s.bsp_splits = st.splits;
    s.bsp_depth = st.depth;
    s.bsp_pieces = st.output_triangles;
  }

 private:
  std::unique_ptr<BspTree> tree_;
  cl::Buffer root_;        // per source triangle: its piece, or ST_BSP_DECISION | its first decision
  cl::Buffer decisions_;   // StBspDecision
  cl::Buffer candidates_;  // the decisions' candidate triangles
};

}  // namespace

MethodEntry bsp_method() {
  MethodEntry e;
  e.info = method_info(Method::bsp, "BSP tree of the scene's triangles (split where they straddle), blended back to front");
  e.make = [] { return std::unique_ptr<RenderingMethod>(new Bsp); };
  return e;
}

}  // namespace strata::detail
