// strata — the BSP tree of the `bsp` transparency method (see bsp_tree.hpp).
#include "bsp_tree.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <string>
#include <utility>

#include <glm/common.hpp>
#include <glm/geometric.hpp>
#include <glm/vec2.hpp>
#include <glm/vector_relational.hpp>

#include "strata/error.hpp"

namespace strata::detail {

namespace {

glm::dvec3 to_d(const Vec3& v) { return {v.x, v.y, v.z}; }
Vec3 to_f(const glm::dvec3& v) {
  return {static_cast<float>(v.x), static_cast<float>(v.y), static_cast<float>(v.z)};
}

bool lex_less(const glm::dvec3& a, const glm::dvec3& b) {
  if (a.x != b.x) return a.x < b.x;
  if (a.y != b.y) return a.y < b.y;
  return a.z < b.z;
}

// Which side of the plane a distance is on: +1 front, -1 back, 0 within epsilon.
int side_of(double d, double epsilon) { return d > epsilon ? 1 : (d < -epsilon ? -1 : 0); }

// How a triangle lies against a plane, from its vertices' sides.
BspSide classify(const std::array<int, 3>& s) {
  bool any_front = s[0] > 0 || s[1] > 0 || s[2] > 0;
  bool any_back = s[0] < 0 || s[1] < 0 || s[2] < 0;
  if (any_front && any_back) return BspSide::Straddling;
  if (any_front) return BspSide::Front;
  if (any_back) return BspSide::Back;
  return BspSide::Coplanar;
}

struct PolyVertex {
  glm::dvec3 position, normal;
};

// Up to 4 vertices of one side of a split triangle, in the triangle's (counter-clockwise) order.
struct Polygon {
  std::array<PolyVertex, 4> v;
  int count = 0;
  void push(const PolyVertex& p) { v[static_cast<size_t>(count++)] = p; }
};

void emit_polygon(const Polygon& poly, const BspTriangle& t, std::vector<BspTriangle>& out) {
  auto make = [&](int a, int b, int c) {
    BspTriangle piece;
    piece.position = {poly.v[static_cast<size_t>(a)].position, poly.v[static_cast<size_t>(b)].position,
                      poly.v[static_cast<size_t>(c)].position};
    piece.normal = {poly.v[static_cast<size_t>(a)].normal, poly.v[static_cast<size_t>(b)].normal,
                    poly.v[static_cast<size_t>(c)].normal};
    piece.material = t.material;
    piece.source = t.source;
    out.push_back(piece);
  };
  if (poly.count == 3) {
    make(0, 1, 2);
  } else if (poly.count == 4) {
    // A convex quad: cut along the shorter diagonal (better shaped pieces); deterministic.
    glm::dvec3 d02 = poly.v[2].position - poly.v[0].position;
    glm::dvec3 d13 = poly.v[3].position - poly.v[1].position;
    if (glm::dot(d02, d02) <= glm::dot(d13, d13)) {
      make(0, 1, 2);
      make(0, 2, 3);
    } else {
      make(1, 2, 3);
      make(1, 3, 0);
    }
  }
}

struct Work {
  uint32_t node;
  uint32_t depth;
  std::vector<uint32_t> ids;  // into the pool of triangles being partitioned
};

constexpr size_t kCandidates = 8;    // splitter candidates tried per node
constexpr size_t kScoreSample = 128;  // triangles each candidate is scored against
constexpr long kSplitWeight = 8;      // score = splits * 8 + |front - back|

// Plane-local 2D geometry for a decision's candidates: points of a plane in an orthonormal basis.
struct PlaneFrame {
  glm::dvec3 u, w;
  explicit PlaneFrame(const glm::dvec3& n) {
    glm::dvec3 axis = std::abs(n.x) <= std::abs(n.y) && std::abs(n.x) <= std::abs(n.z)
                          ? glm::dvec3(1, 0, 0)
                          : (std::abs(n.y) <= std::abs(n.z) ? glm::dvec3(0, 1, 0) : glm::dvec3(0, 0, 1));
    u = glm::normalize(glm::cross(n, axis));
    w = glm::cross(n, u);
  }
  glm::dvec2 operator()(const glm::dvec3& p) const { return {glm::dot(p, u), glm::dot(p, w)}; }
};

double cross2(const glm::dvec2& a, const glm::dvec2& b) { return a.x * b.y - a.y * b.x; }

double point_segment_distance(const glm::dvec2& p, const glm::dvec2& a, const glm::dvec2& b) {
  glm::dvec2 ab = b - a;
  double len2 = glm::dot(ab, ab);
  double t = len2 > 0 ? std::clamp(glm::dot(p - a, ab) / len2, 0.0, 1.0) : 0.0;
  return glm::length(p - (a + t * ab));
}

double segment_distance(const glm::dvec2& a, const glm::dvec2& b, const glm::dvec2& c, const glm::dvec2& d) {
  if (cross2(b - a, c - a) * cross2(b - a, d - a) < 0 && cross2(d - c, a - c) * cross2(d - c, b - c) < 0) return 0;
  return std::min({point_segment_distance(a, c, d), point_segment_distance(b, c, d), point_segment_distance(c, a, b),
                   point_segment_distance(d, a, b)});
}

// Distance from segment ab to triangle t (0 where they overlap), all in one plane.
double segment_triangle_distance(const glm::dvec2& a, const glm::dvec2& b, const std::array<glm::dvec2, 3>& t) {
  auto inside = [&](const glm::dvec2& p) {
    double c0 = cross2(t[1] - t[0], p - t[0]), c1 = cross2(t[2] - t[1], p - t[1]), c2 = cross2(t[0] - t[2], p - t[2]);
    return (c0 >= 0 && c1 >= 0 && c2 >= 0) || (c0 <= 0 && c1 <= 0 && c2 <= 0);
  };
  if (inside(a) || inside(b)) return 0;
  return std::min({segment_distance(a, b, t[0], t[1]), segment_distance(a, b, t[1], t[2]),
                   segment_distance(a, b, t[2], t[0])});
}

}  // namespace

BspSide split_triangle(const BspTriangle& t, const BspPlane& plane, double epsilon,
                       std::vector<BspTriangle>& front, std::vector<BspTriangle>& back) {
  std::array<double, 3> d{};
  std::array<int, 3> s{};
  for (size_t i = 0; i < 3; ++i) {
    d[i] = plane.distance(t.position[i]);
    s[i] = side_of(d[i], epsilon);
  }
  BspSide side = classify(s);
  if (side == BspSide::Front) front.push_back(t);
  if (side == BspSide::Back) back.push_back(t);
  if (side != BspSide::Straddling) return side;

  glm::dvec3 face = glm::cross(t.position[1] - t.position[0], t.position[2] - t.position[0]);
  double face_length = glm::length(face);
  glm::dvec3 face_normal = face_length > 0 ? face / face_length : glm::dvec3(0);

  Polygon f, b;
  for (size_t i = 0; i < 3; ++i) {
    size_t j = (i + 1) % 3;
    PolyVertex vi{t.position[i], t.normal[i]};
    if (s[i] >= 0) f.push(vi);
    if (s[i] <= 0) b.push(vi);
    if (s[i] * s[j] < 0) {
      // The cut point of edge i-j, computed from its endpoints in a canonical order so that a
      // triangle sharing the edge (traversing it the other way) gets the same bits: no cracks.
      size_t p = i, q = j;
      if (lex_less(t.position[j], t.position[i])) std::swap(p, q);
      double u = d[p] / (d[p] - d[q]);
      PolyVertex cut;
      cut.position = t.position[p] + u * (t.position[q] - t.position[p]);
      glm::dvec3 n = t.normal[p] + u * (t.normal[q] - t.normal[p]);
      double len = glm::length(n);
      cut.normal = len > 0 ? n / len : face_normal;
      f.push(cut);
      b.push(cut);
    }
  }
  emit_polygon(f, t, front);
  emit_polygon(b, t, back);
  return side;
}

BspTree BspTree::build(const Scene& scene) {
  auto start = std::chrono::steady_clock::now();
  BspTree tree;
  const uint32_t n = scene.triangle_count();
  if (scene.positions.size() < size_t{3} * n || scene.normals.size() < size_t{3} * n)
    throw Error(scene.source + ": BSP tree: " + std::to_string(n) + " triangles but " +
                std::to_string(scene.positions.size()) + " positions and " +
                std::to_string(scene.normals.size()) + " normals");
  tree.stats_.input_triangles = n;

  // epsilon = 1e-6 * max(bounding-box diagonal, largest |coordinate|)  (see bsp_tree.hpp)
  glm::dvec3 lo(0), hi(0);
  double max_abs = 0;
  for (size_t i = 0; i < size_t{3} * n; ++i) {
    glm::dvec3 p = to_d(scene.positions[i]);
    lo = i == 0 ? p : glm::min(lo, p);
    hi = i == 0 ? p : glm::max(hi, p);
    max_abs = std::max({max_abs, std::abs(p.x), std::abs(p.y), std::abs(p.z)});
  }
  const double eps = 1e-6 * std::max(glm::length(hi - lo), max_abs);
  tree.epsilon_ = eps;

  // Every piece lies in its source triangle's plane; a source too thin to define one (height
  // below eps / 1000, e.g. zero area) is never a splitter.
  std::vector<BspPlane> planes(n);
  std::vector<uint8_t> has_plane(n, 0);
  std::vector<BspTriangle> pool;
  pool.reserve(size_t{2} * n);
  for (uint32_t t = 0; t < n; ++t) {
    BspTriangle tri;
    for (size_t k = 0; k < 3; ++k) {
      tri.position[k] = to_d(scene.positions[size_t{3} * t + k]);
      tri.normal[k] = to_d(scene.normals[size_t{3} * t + k]);
    }
    tri.material = scene.triangle_material[t];
    tri.source = t;
    glm::dvec3 c = glm::cross(tri.position[1] - tri.position[0], tri.position[2] - tri.position[0]);
    double area2 = glm::length(c);
    double longest = std::max({glm::length(tri.position[1] - tri.position[0]),
                               glm::length(tri.position[2] - tri.position[1]),
                               glm::length(tri.position[0] - tri.position[2])});
    if (area2 > 0 && area2 > 1e-3 * eps * longest) {
      planes[t].normal = c / area2;
      planes[t].offset = glm::dot(planes[t].normal, tri.position[0]);
      has_plane[t] = 1;
    }
    pool.push_back(tri);
  }
  // Splits can multiply pieces; a scene needing this many is beyond what the method is for.
  const size_t max_pieces = size_t{32} * n + (size_t{1} << 20);

  std::vector<Work> stack;
  if (n > 0) {
    tree.nodes_.emplace_back();
    Work root{0, 1, {}};
    root.ids.resize(n);
    for (uint32_t t = 0; t < n; ++t) root.ids[t] = t;
    stack.push_back(std::move(root));
  }
  std::vector<BspTriangle> front_pieces, back_pieces;
  std::vector<uint32_t> candidates;
  while (!stack.empty()) {
    Work work = std::move(stack.back());
    stack.pop_back();
    const std::vector<uint32_t>& ids = work.ids;
    const size_t count = ids.size();
    tree.stats_.depth = std::max(tree.stats_.depth, work.depth);

    // Candidates: triangles at evenly spaced places of the list (the next one with a plane),
    // distinct planes only. Each is scored on an evenly spaced sample of the list.
    candidates.clear();
    for (size_t k = 0; k < kCandidates && k < count; ++k) {
      for (size_t pos = k * count / std::min(kCandidates, count); pos < count; ++pos) {
        uint32_t src = pool[ids[pos]].source;
        if (!has_plane[src]) continue;
        if (std::find(candidates.begin(), candidates.end(), src) == candidates.end())
          candidates.push_back(src);
        break;
      }
    }
    const size_t sample = std::min(count, kScoreSample);
    uint32_t best_source = 0;
    bool have_splitter = !candidates.empty();
    if (candidates.size() == 1) {
      best_source = candidates[0];
    } else if (candidates.size() > 1) {
      long best_score = 0;
      for (size_t c = 0; c < candidates.size(); ++c) {
        const BspPlane& plane = planes[candidates[c]];
        long splits = 0, front = 0, back = 0;
        for (size_t k = 0; k < sample; ++k) {
          const BspTriangle& t = pool[ids[k * count / sample]];
          if (t.source == candidates[c]) continue;
          std::array<int, 3> s{};
          for (size_t v = 0; v < 3; ++v) s[v] = side_of(plane.distance(t.position[v]), eps);
          switch (classify(s)) {
            case BspSide::Straddling: ++splits; ++front; ++back; break;
            case BspSide::Front: ++front; break;
            case BspSide::Back: ++back; break;
            case BspSide::Coplanar: break;
          }
        }
        long score = splits * kSplitWeight + std::labs(front - back);
        if (c == 0 || score < best_score) {
          best_score = score;
          best_source = candidates[c];
        }
      }
    }

    BspNode& node = tree.nodes_[work.node];
    node.first_triangle = static_cast<uint32_t>(tree.source_.size());
    auto keep = [&](const BspTriangle& t) {
      for (size_t k = 0; k < 3; ++k) {
        tree.positions_.push_back(t.position[k]);
        tree.normals_.push_back(t.normal[k]);
      }
      tree.material_.push_back(t.material);
      tree.source_.push_back(t.source);
    };
    Work front_work{0, work.depth + 1, {}}, back_work{0, work.depth + 1, {}};
    if (!have_splitter) {
      // Only triangles without area are left: keep them all here, in any order.
      node.plane.normal = glm::dvec3(0, 0, 1);
      node.plane.offset = pool[ids[0]].position[0].z;
      for (uint32_t id : ids) keep(pool[id]);
    } else {
      node.plane = planes[best_source];
      node.splitter = best_source;
      const BspPlane plane = node.plane;
      for (uint32_t id : ids) {
        if (pool[id].source == best_source) {  // pieces of the splitter: in its plane
          keep(pool[id]);
          continue;
        }
        front_pieces.clear();
        back_pieces.clear();
        switch (split_triangle(pool[id], plane, eps, front_pieces, back_pieces)) {
          case BspSide::Coplanar: keep(pool[id]); break;
          case BspSide::Front: front_work.ids.push_back(id); break;
          case BspSide::Back: back_work.ids.push_back(id); break;
          case BspSide::Straddling:
            ++tree.stats_.splits;
            for (const BspTriangle& p : front_pieces) {
              front_work.ids.push_back(static_cast<uint32_t>(pool.size()));
              pool.push_back(p);
            }
            for (const BspTriangle& p : back_pieces) {
              back_work.ids.push_back(static_cast<uint32_t>(pool.size()));
              pool.push_back(p);
            }
            break;
        }
      }
      if (pool.size() > max_pieces)
        throw Error(scene.source + ": BSP tree: splitting " + std::to_string(n) +
                    " triangles made more than " + std::to_string(max_pieces) + " pieces");
    }
    tree.nodes_[work.node].triangle_count =
        static_cast<uint32_t>(tree.source_.size()) - tree.nodes_[work.node].first_triangle;
    work.ids.clear();
    work.ids.shrink_to_fit();
    // Back pushed first: the front subtree is built (and its pieces numbered) first.
    if (!back_work.ids.empty()) {
      back_work.node = static_cast<uint32_t>(tree.nodes_.size());
      tree.nodes_[work.node].back = back_work.node;
      tree.nodes_.emplace_back();
      stack.push_back(std::move(back_work));
    }
    if (!front_work.ids.empty()) {
      front_work.node = static_cast<uint32_t>(tree.nodes_.size());
      tree.nodes_[work.node].front = front_work.node;
      tree.nodes_.emplace_back();
      stack.push_back(std::move(front_work));
    }
  }

  tree.build_decisions(scene);
  tree.stats_.nodes = static_cast<uint32_t>(tree.nodes_.size());
  tree.stats_.output_triangles = tree.triangle_count();
  tree.stats_.build_ms =
      std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
  return tree;
}

Scene BspTree::split_scene(const Scene& original) const {
  Scene out = original;
  const uint32_t count = triangle_count();
  out.positions.resize(size_t{3} * count);
  out.normals.resize(size_t{3} * count);
  for (size_t i = 0; i < size_t{3} * count; ++i) {
    out.positions[i] = to_f(positions_[i]);
    out.normals[i] = to_f(normals_[i]);
  }
  out.triangle_material = material_;
  out.objects.assign(1, Object{"bsp", 0, count});
  return out;
}

void BspTree::build_decisions(const Scene& scene) {
  const uint32_t sources = stats_.input_triangles, pieces = triangle_count();
  const uint32_t node_count = static_cast<uint32_t>(nodes_.size());
  constexpr uint32_t kNone = BspNode::kNone;
  std::vector<uint32_t> node_of(pieces), parent(node_count, kNone);
  for (uint32_t n = 0; n < node_count; ++n) {
    const BspNode& nd = nodes_[n];
    for (uint32_t i = 0; i < nd.triangle_count; ++i) node_of[nd.first_triangle + i] = n;
    for (uint32_t c : {nd.front, nd.back})
      if (c != kNone) parent[c] = n;
  }
  // each source's pieces, in piece order
  std::vector<uint32_t> first(size_t{sources} + 1, 0), by_source(pieces);
  for (uint32_t p = 0; p < pieces; ++p) ++first[source_[p] + 1];
  for (uint32_t s = 0; s < sources; ++s) first[s + 1] += first[s];
  {
    std::vector<uint32_t> cursor(first.begin(), first.end() - 1);
    for (uint32_t p = 0; p < pieces; ++p) by_source[cursor[source_[p]]++] = p;
  }
  source_root_.assign(sources, 0);
  decisions_.clear();
  candidates_.clear();
  // Stamps by source: in_subtree[n] == s when s has a piece under node n; kept[n] == s when s has
  // a piece at n itself, the first of which is kept_piece[n].
  std::vector<uint32_t> in_subtree(node_count, kNone), kept(node_count, kNone), kept_piece(node_count, 0);
  struct Pending {
    uint32_t node;
    uint32_t decision;  // kNone: the source's root
    bool front;
  };
  std::vector<Pending> stack;
  for (uint32_t s = 0; s < sources; ++s) {
    const uint32_t* ps = by_source.data() + first[s];
    const uint32_t count = first[s + 1] - first[s];
    if (count == 0) continue;  // (every source has a piece; kept for safety)
    if (count == 1) {
      source_root_[s] = ps[0];
      continue;
    }
    for (uint32_t i = 0; i < count; ++i) {
      uint32_t n = node_of[ps[i]];
      if (kept[n] != s) kept[n] = s, kept_piece[n] = ps[i];
      for (uint32_t x = n; x != kNone && in_subtree[x] != s; x = parent[x]) in_subtree[x] = s;
    }
    std::array<glm::dvec3, 3> v;
    for (size_t k = 0; k < 3; ++k) v[k] = to_d(scene.positions[size_t{3} * s + k]);
    stack.clear();
    stack.push_back({0, kNone, false});
    while (!stack.empty()) {
      Pending at = stack.back();
      stack.pop_back();
      uint32_t n = at.node, target = 0;
      for (;;) {  // down the nodes where the source's part lies on one side only
        const BspNode& nd = nodes_[n];
        bool k = kept[n] == s, f = nd.front != kNone && in_subtree[nd.front] == s,
             b = nd.back != kNone && in_subtree[nd.back] == s;
        if (!f && !b) {
          target = kept_piece[n];
          break;
        }
        if (!k && (f != b)) {
          n = f ? nd.front : nd.back;
          continue;
        }
        BspDecision d;
        d.node = n;
        for (size_t i = 0; i < 3; ++i) d.distance[i] = nd.plane.distance(v[i]);
        add_candidates(d, s, v, k);
        d.front = f ? 0 : kept_piece[n];
        d.back = b ? 0 : kept_piece[n];
        target = BspDecision::kDecision | static_cast<uint32_t>(decisions_.size());
        if (b) stack.push_back({nd.back, static_cast<uint32_t>(decisions_.size()), false});
        if (f) stack.push_back({nd.front, static_cast<uint32_t>(decisions_.size()), true});
        decisions_.push_back(d);
        break;
      }
      if (at.decision == kNone)
        source_root_[s] = target;
      else if (at.front)
        decisions_[at.decision].front = target;
      else
        decisions_[at.decision].back = target;
    }
  }
}

void BspTree::add_candidates(BspDecision& d, uint32_t source, const std::array<glm::dvec3, 3>& v, bool kept) {
  const BspNode& nd = nodes_[d.node];
  d.first_candidate = static_cast<uint32_t>(candidates_.size());
  candidates_.push_back(nd.splitter);
  // Where the plane cuts the source triangle: its vertices on the plane and its edges' crossings.
  std::array<int, 3> side{};
  for (size_t i = 0; i < 3; ++i) side[i] = side_of(d.distance[i], epsilon_);
  std::vector<glm::dvec3> cut;
  for (size_t i = 0; i < 3; ++i) {
    size_t j = (i + 1) % 3;
    if (side[i] == 0) cut.push_back(v[i]);
    if (side[i] * side[j] < 0) cut.push_back(v[i] + d.distance[i] / (d.distance[i] - d.distance[j]) * (v[j] - v[i]));
  }
  const double reach = candidate_reach();
  PlaneFrame frame(nd.plane.normal);
  glm::dvec2 a(0), b(0);
  // a source partly kept at the node is nearly in its plane: any coplanar piece near the whole
  // source (by bounding boxes) may be what a fragment is compared with
  const bool segment = !kept && cut.size() >= 2;
  glm::dvec3 lo = glm::min(glm::min(v[0], v[1]), v[2]) - reach, hi = glm::max(glm::max(v[0], v[1]), v[2]) + reach;
  if (segment) {
    size_t best_i = 0, best_j = 1;
    double best = -1;
    for (size_t i = 0; i < cut.size(); ++i)
      for (size_t j = i + 1; j < cut.size(); ++j) {
        double l = glm::length(cut[i] - cut[j]);
        if (l > best) best = l, best_i = i, best_j = j;
      }
    a = frame(cut[best_i]);
    b = frame(cut[best_j]);
  }
  for (uint32_t q = nd.first_triangle; q < nd.first_triangle + nd.triangle_count; ++q) {
    uint32_t c = source_[q];
    if (c == source) continue;
    bool listed = false;
    for (uint32_t i = d.first_candidate; i < candidates_.size() && !listed; ++i) listed = candidates_[i] == c;
    if (listed) continue;
    const glm::dvec3* p = &positions_[size_t{3} * q];
    bool near;
    if (segment) {
      near = segment_triangle_distance(a, b, {frame(p[0]), frame(p[1]), frame(p[2])}) <= reach;
    } else {
      glm::dvec3 plo = glm::min(glm::min(p[0], p[1]), p[2]), phi = glm::max(glm::max(p[0], p[1]), p[2]);
      near = glm::all(glm::lessThanEqual(plo, hi)) && glm::all(glm::lessThanEqual(lo, phi));
    }
    if (near) candidates_.push_back(c);
  }
  d.candidate_count = static_cast<uint32_t>(candidates_.size()) - d.first_candidate;
}

uint32_t BspTree::piece_at(uint32_t source, double u, double v) const {
  uint32_t t = source_root_.at(source);
  while (t & BspDecision::kDecision) {
    const BspDecision& d = decisions_[t & ~BspDecision::kDecision];
    double dist = d.distance[0] + u * (d.distance[1] - d.distance[0]) + v * (d.distance[2] - d.distance[0]);
    t = dist > 0 ? d.front : d.back;
  }
  return t;
}

bool BspTree::eye_in_front(uint32_t node, const glm::vec3& eye) const {
  return nodes_.at(node).plane.distance(glm::dvec3(eye)) > 0;
}

void BspTree::back_to_front(const glm::vec3& eye, std::vector<uint32_t>& order) const {
  order.clear();
  if (nodes_.empty()) return;
  order.reserve(triangle_count());
  const glm::dvec3 e(eye);
  // Entries: node << 1 to visit a subtree, node << 1 | 1 to list the node's own pieces. The
  // stack holds at most 2 entries per level plus one.
  thread_local std::vector<uint32_t> stack;
  stack.clear();
  stack.reserve(size_t{2} * stats_.depth + 2);
  stack.push_back(0);
  while (!stack.empty()) {
    uint32_t entry = stack.back();
    stack.pop_back();
    const BspNode& node = nodes_[entry >> 1];
    if (entry & 1u) {
      for (uint32_t i = 0; i < node.triangle_count; ++i) order.push_back(node.first_triangle + i);
      continue;
    }
    // Far side first: pushed last. The eye on the plane counts as on its back side (as in
    // eye_in_front, which the renderer's fragment classification uses).
    bool eye_in_front = node.plane.distance(e) > 0;
    uint32_t near_child = eye_in_front ? node.front : node.back;
    uint32_t far_child = eye_in_front ? node.back : node.front;
    if (near_child != BspNode::kNone) stack.push_back(near_child << 1);
    stack.push_back(entry | 1u);
    if (far_child != BspNode::kNone) stack.push_back(far_child << 1);
  }
}

}  // namespace strata::detail
