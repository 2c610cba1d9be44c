// strata — the rendering methods, each one function over the pipeline's stages.
#include "methods.hpp"

#include <algorithm>
#include <glm/glm.hpp>
#include <numeric>

namespace strata::detail {
namespace {

constexpr uint64_t kFragmentBytes = sizeof(uint64_t) + 4 * sizeof(float);  // key + premultiplied RGBA

void record(FrameStats& s, const Pipeline::Coverage& c) {
  s.fragments = c.fragments;
  s.max_depth_complexity = c.max_depth_complexity;
  s.mean_depth_complexity = c.covered_pixels ? double(c.fragments) / double(c.covered_pixels) : 0.0;
}

void opaque(Pipeline& p, const Pipeline::Geometry& g, const RenderOptions& o, FrameStats& s) {
  auto r = p.raster_layer(g, opaque_layer(o.read_nearest_keys), "raster.layer");
  record(s, r.coverage);
  s.passes = 1;
  s.layers = 1;
}

uint32_t stipple_pattern(StipplePattern pattern) {
  switch (pattern) {
    case StipplePattern::checker: return ST_STIPPLE_CHECKER;
    case StipplePattern::bayer4: return ST_STIPPLE_BAYER4;
    case StipplePattern::bayer8: return ST_STIPPLE_BAYER8;
    case StipplePattern::random: return ST_STIPPLE_RANDOM;
  }
  throw Error("RenderOptions::pattern: no such stipple pattern (" + std::to_string(int(pattern)) + ")");
}

// Screen-door transparency: one opaque pass in which a fragment survives where the pattern's
// threshold is below its alpha.
void stipple(Pipeline& p, const Pipeline::Geometry& g, const RenderOptions& o, FrameStats& s) {
  auto r = p.raster_layer(g, layer_params(ST_PEEL_NONE, stipple_pattern(o.pattern), ST_RESOLVE_OPAQUE, o.read_nearest_keys),
                          "raster.stipple");
  record(s, r.coverage);
  s.passes = 1;
  s.layers = 1;
}

// Depth peeling (Everitt 2001): one pass per layer, each keeping the nearest fragment behind the
// previous layer, under-composited front to back. By the key, coplanar fragments are peeled one
// after the other; `classic` compares depth only and loses all but one of them.
void depth_peeling(Pipeline& p, const Pipeline::Geometry& g, const RenderOptions& o, FrameStats& s, bool classic) {
  p.peel_init(g);
  StLayerParams lp = layer_params(classic ? ST_PEEL_DEPTH : ST_PEEL_KEY, ST_STIPPLE_NONE, ST_RESOLVE_UNDER, false);
  for (uint32_t pass = 1;; ++pass) {
    auto r = p.raster_layer(g, lp, "raster.peel");
    s.passes = pass;
    if (pass == 1) record(s, r.coverage);
    if (r.won == 0) break;  // the occlusion query: nothing left behind the last layer
    s.layers = pass;
    if (o.layers > 0 && pass >= uint32_t(o.layers)) break;
    if (o.tolerance > 0 && r.max_transmittance < o.tolerance) break;
  }
  p.finish_under(g);
}

// The fragment-buffer methods: a count pass, then each tile composited while its fragments are
// in cache, with a scratch for the largest tile's fragments for each of up to 64 concurrent
// tiles, fewer within the memory budget. Returns false when one tile alone exceeds it. With
// `only_flagged`, only the tiles raster_exact left to the lists.
bool fragment_composite(Pipeline& p, const Pipeline::Geometry& g, const RenderOptions& o, FrameStats& s,
                        const std::vector<uint64_t>* order, const Pipeline::Pieces* pieces = nullptr,
                        bool only_flagged = false) {
  constexpr uint32_t kMaxSlots = 64;  // enough to balance the threads; more only costs memory
  std::vector<uint32_t> start;
  record(s, p.count_fragments(g, start, only_flagged));
  s.passes = 2;  // count, fill
  s.layers = s.max_depth_complexity;
  uint64_t capacity = 0;
  for (uint32_t t = 0; t < g.tiles; ++t) capacity = std::max<uint64_t>(capacity, start[t + 1] - start[t]);
  capacity = std::max<uint64_t>(capacity, 1);
  uint64_t slots = std::min<uint64_t>(kMaxSlots, g.tiles);
  if (o.memory_budget) slots = std::min<uint64_t>(slots, o.memory_budget / (capacity * kFragmentBytes));
  if (slots == 0) return false;
  p.fill_and_composite(g, uint32_t(slots), uint32_t(capacity), order, pieces, only_flagged);
  s.tile_slots = uint32_t(slots);
  s.fragment_bytes = slots * capacity * kFragmentBytes;
  return true;
}

// The exact method: every fragment of each pixel, sorted by the key, composited. One pass with
// no fragment storage (raster_exact); the tiles of more triangles than it sorts go to the
// fragment lists, and when one such tile's fragments exceed the memory budget, depth peeling
// the frame until done gives the same image.
void abuffer(Pipeline& p, const Pipeline::Geometry& g, const RenderOptions& o, FrameStats& s) {
  auto r = p.raster_exact(g);
  record(s, r.coverage);
  s.passes = 1;
  s.layers = s.max_depth_complexity;
  s.tile_slots = 0;
  s.fragment_bytes = 0;
  if (r.won == 0) return;
  if (fragment_composite(p, g, o, s, nullptr, nullptr, true)) {
    s.passes += 1;  // the exact pass, then count and fill
    return;
  }
  // one tile's fragments exceed the budget: peel until done (same order, same arithmetic)
  FrameStats peel;
  depth_peeling(p, g, RenderOptions{}, peel, false);
  s.passes += peel.passes;
  s.layers = peel.layers;
  s.tile_slots = 0;
  s.fragment_bytes = 0;
}

// The painter's order, front first, as table[2·key id + back_facing] (the fragments' keys carry
// key ids): objects by the distance of their centre from the eye; within an object, later
// triangles (by index: the painter's draw order is the list's) are drawn over earlier ones, and
// with `faces` (the seed's two passes for convex objects) front faces over back faces.
std::vector<uint64_t> painter_order(const Pipeline& p, bool faces) {
  const Scene& sc = p.scene();
  const auto& centres = p.object_centres();
  glm::vec3 eye = p.view_eye();  // a reflected view sorts for its mirrored eye
  std::vector<uint32_t> objects(sc.objects.size());
  std::iota(objects.begin(), objects.end(), 0u);
  std::vector<float> dist(objects.size());
  for (uint32_t i : objects) dist[i] = glm::length(centres[i] - eye);
  std::stable_sort(objects.begin(), objects.end(), [&](uint32_t a, uint32_t b) { return dist[a] < dist[b]; });
  const std::vector<uint32_t>& key_id = p.key_ids();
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
void check_painter_scene(const Scene& sc, Method method) {
  if (sc.objects.empty() && sc.triangle_count() > 0)
    throw Error("method " + to_string(method) + ": the scene has no objects, and the painter's order sorts objects "
                "(give its triangles an Object)");
}

void painter(Pipeline& p, const Pipeline::Geometry& g, const RenderOptions& o, FrameStats& s, bool faces) {
  check_painter_scene(p.scene(), o.method);
  std::vector<uint64_t> order = painter_order(p, faces);
  if (!fragment_composite(p, g, o, s, &order))
    throw Error("memory budget of " + std::to_string(o.memory_budget) + " bytes is below one tile's fragments",
                ErrorKind::OutOfResources);
}

// Weighted blended OIT: one pass, order-independent weighted average (McGuire & Bavoil 2013).
void wboit(Pipeline& p, const Pipeline::Geometry& g, const RenderOptions&, FrameStats& s) {
  record(s, p.raster_wboit(g).coverage);
  s.passes = 1;
  s.layers = 1;
}

constexpr int kKBufferMax = 8;  // kernels/oit.cl KBUFFER_MAX
constexpr int kKBufferDefault = 4;

// The K nearest fragments kept, the rest merged behind them as they arrive.
void kbuffer(Pipeline& p, const Pipeline::Geometry& g, const RenderOptions& o, FrameStats& s) {
  uint32_t k = uint32_t(o.layers > 0 ? o.layers : kKBufferDefault);
  record(s, p.raster_kbuffer(g, k).coverage);
  s.passes = 1;
  s.layers = k;
}

// Dual depth peeling: each pass peels the nearest and the farthest remaining layer.
void dual_peeling(Pipeline& p, const Pipeline::Geometry& g, const RenderOptions& o, FrameStats& s) {
  p.dual_init(g);
  uint32_t max_passes = o.layers > 0 ? uint32_t(o.layers + 1) / 2 : ~0u;
  for (uint32_t pass = 1;; ++pass) {
    auto r = p.raster_dual_peel(g);
    s.passes = pass;
    if (pass == 1) record(s, r.coverage);
    if (r.won == 0) break;
    s.layers = std::min(2 * pass, s.max_depth_complexity);
    if (pass >= max_passes) break;
  }
  p.finish_dual(g);
}

// The seed's object-space method: the BSP tree's pieces in its back-to-front order for the eye
// (built once per scene; the traversal is per-view host work inside the frame). The original
// triangles are rasterized and each fragment is classified into its piece, so the coverage is
// exactly the scene's and only the order comes from the tree. Where a triangle was split by a
// node's plane, the fragment goes to the near side iff its key is below the key, at that pixel,
// of the triangle kept at the node that covers it (raster.cl bsp_row_pieces), so the order agrees
// with the key's wherever both have fragments; the near side is the eye's, as in the traversal.
void bsp(Pipeline& p, const Pipeline::Geometry& g, const RenderOptions& o, FrameStats& s, const BspState& b) {
  const BspTree& tree = b.tree;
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
  std::vector<uint64_t> order(tree.triangle_count());
  uint64_t groups = 0;
  for (size_t k = 0; k < back_to_front.size(); ++k)
    groups += k == 0 || node_of[back_to_front[k]] != node_of[back_to_front[k - 1]];
  uint64_t group = groups;
  for (size_t k = 0; k < back_to_front.size(); ++k) {
    uint32_t piece = back_to_front[k];
    group -= k == 0 || node_of[piece] != node_of[back_to_front[k - 1]];
    order[piece] = group;
  }
  Pipeline::Pieces pieces{&b.root, &b.decisions, &b.candidates, &eye_front};
  if (!fragment_composite(p, g, o, s, &order, &pieces))
    throw Error("memory budget of " + std::to_string(o.memory_budget) + " bytes is below one tile's fragments",
                ErrorKind::OutOfResources);
  const BspStats& st = tree.stats();
  s.bsp_build_ms = st.build_ms;
  s.bsp_nodes = st.nodes;
  s.bsp_splits = st.splits;
  s.bsp_depth = st.depth;
  s.bsp_pieces = st.output_triangles;
}

struct MethodEntry {
  MethodInfo info;
  bool takes_layers;
  void (*run)(Pipeline&, const Pipeline::Geometry&, const RenderOptions&, FrameStats&);
};

MethodInfo info(Method method, const char* summary) { return {method, to_string(method), summary}; }

// In the order of Method.
const std::vector<MethodEntry>& registry() {
  static const std::vector<MethodEntry> m = {
      {info(Method::opaque, "nearest fragment per pixel by the (depth, id) key, shaded; alpha ignored"), false, opaque},
      {info(Method::abuffer, "exact: every fragment of a pixel, sorted by the key, composited; memory budget"),
       false, abuffer},
      {info(Method::peel, "depth peeling by the (depth, id) key: a pass per layer; layers N, tolerance T"), true,
       [](Pipeline& p, const Pipeline::Geometry& g, const RenderOptions& o, FrameStats& s) {
         depth_peeling(p, g, o, s, false);
       }},
      {info(Method::peel_classic, "depth peeling comparing depth only: loses coplanar fragments"), true,
       [](Pipeline& p, const Pipeline::Geometry& g, const RenderOptions& o, FrameStats& s) {
         depth_peeling(p, g, o, s, true);
       }},
      {info(Method::dual_peel, "dual depth peeling: nearest and farthest layer per pass, N/2+1 passes; layers N"),
       true, dual_peeling},
      {info(Method::wboit, "weighted blended OIT: one pass, a depth-weighted average; approximate"), false, wboit},
      {info(Method::kbuffer, "the K nearest fragments per pixel, the rest merged behind them; layers K (default 4)"),
       true, kbuffer},
      {info(Method::stipple, "screen-door: one opaque pass through a threshold pattern (checker, bayer4, bayer8, "
                             "random)"),
       false, stipple},
      {info(Method::sorted, "painter's: objects back to front by centre distance, blended in that order"), false,
       [](Pipeline& p, const Pipeline::Geometry& g, const RenderOptions& o, FrameStats& s) {
         painter(p, g, o, s, false);
       }},
      {info(Method::convex, "objects sorted, each drawn back faces first, then front faces (exact for convex)"), false,
       [](Pipeline& p, const Pipeline::Geometry& g, const RenderOptions& o, FrameStats& s) {
         painter(p, g, o, s, true);
       }},
      {info(Method::bsp, "BSP tree of the scene's triangles (split where they straddle), blended back to front"), false,
       nullptr},
  };
  return m;
}

const MethodEntry& find(Method method) {
  for (const auto& m : registry())
    if (m.info.method == method) return m;
  throw Error("RenderOptions::method: no such method (" + std::to_string(int(method)) + ")");
}

}  // namespace

void check_method_options(const RenderOptions& o, const Scene& scene, bool mirrors) {
  const MethodEntry& m = find(o.method);
  const std::string name = m.info.name;
  if (o.layers < 0) throw Error("RenderOptions::layers must not be negative, got " + std::to_string(o.layers));
  if (o.layers > 0 && !m.takes_layers) throw Error("layers: method '" + name + "' does not take a layer count");
  if (!(o.tolerance >= 0.0f && o.tolerance < 1.0f))
    throw Error("RenderOptions::tolerance must be in [0, 1), got " + std::to_string(o.tolerance));
  if (o.tolerance > 0 && o.method != Method::peel && o.method != Method::peel_classic && !mirrors)
    throw Error("tolerance: method '" + name + "' does not peel front to back, and the scene has no mirrors");
  if (o.method == Method::kbuffer && o.layers > kKBufferMax)
    throw Error("layers: kbuffer keeps at most " + std::to_string(kKBufferMax) + " fragments a pixel, got " +
                std::to_string(o.layers));
  if (o.method == Method::stipple) stipple_pattern(o.pattern);
  if (o.method == Method::sorted || o.method == Method::convex) check_painter_scene(scene, o.method);
}

void run_method(Pipeline& p, const Pipeline::Geometry& g, const RenderOptions& o, FrameStats& s, const BspState* b) {
  const MethodEntry& m = find(o.method);
  if (m.run) return m.run(p, g, o, s);
  if (!b) throw Error("internal: method '" + m.info.name + "' needs its BSP tree", ErrorKind::Internal);
  bsp(p, g, o, s, *b);
}

std::unique_ptr<BspState> make_bsp_state(Pipeline& p) {
  auto b = std::make_unique<BspState>(BspState{BspTree::build(p.scene()), {}, {}, {}});
  const BspTree& tree = b->tree;
  std::vector<StBspDecision> decisions;
  decisions.reserve(tree.decisions().size());
  for (const BspDecision& d : tree.decisions()) {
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
  b->root = p.upload_static(tree.source_root(), "bsp source roots");
  b->decisions = p.upload_static(decisions, "bsp decisions");
  b->candidates = p.upload_static(tree.candidates(), "bsp decision candidates");
  return b;
}

bool uses_bsp(Method method) { return method == Method::bsp; }

}  // namespace strata::detail

namespace strata {
const std::vector<MethodInfo>& methods() {
  static const std::vector<MethodInfo> infos = [] {
    std::vector<MethodInfo> v;
    for (const auto& m : detail::registry()) v.push_back(m.info);
    return v;
  }();
  return infos;
}
}  // namespace strata
