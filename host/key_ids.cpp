// strata — the key id of every triangle: its rank in a canonical order of the scene's triangles
// by content (docs/rasterization.md §6), so that the depth key does not depend on where a triangle
// sits in the scene's list.
#include <algorithm>
#include <array>
#include <cstring>
#include <numeric>
#include <string>

#include "pipeline.hpp"
#include "strata/error.hpp"
#include "strata/scene.hpp"

namespace strata {

namespace {

uint32_t bits(float f) {
  uint32_t b;
  std::memcpy(&b, &f, sizeof b);
  return b;
}

// The first differing coordinate of two vertex triples, compared as unsigned bit patterns: -1, 0, 1.
int compare_vertices(const Vec3* a, const Vec3* b) {
  for (int k = 0; k < 3; ++k)
    for (float Vec3::*c : {&Vec3::x, &Vec3::y, &Vec3::z}) {
      uint32_t x = bits(a[k].*c), y = bits(b[k].*c);
      if (x != y) return x < y ? -1 : 1;
    }
  return 0;
}

// A float's bits mapped so that unsigned order is numeric order (−0 just below +0).
uint32_t ordered(float f) {
  uint32_t b = bits(f);
  return (b & 0x80000000u) ? ~b : b | 0x80000000u;
}

// Bits 0..20 of v spread to every third bit.
uint64_t spread3(uint32_t v) {
  uint64_t x = v & 0x1fffffu;
  x = (x | x << 32) & 0x1f00000000ffffull;
  x = (x | x << 16) & 0x1f0000ff0000ffull;
  x = (x | x << 8) & 0x100f00f00f00f00full;
  x = (x | x << 4) & 0x10c30c30c30c30c3ull;
  x = (x | x << 2) & 0x1249249249249249ull;
  return x;
}

// The Morton code of a position's top 21 ordered bits per axis (sign, exponent and 12 mantissa
// bits): triangles near each other in space get near codes at every scale, so the records that
// setup writes in key-id order, and each tile's bin, lie close together in memory.
uint64_t morton(const Vec3& v) {
  return spread3(ordered(v.x) >> 11) << 2 | spread3(ordered(v.y) >> 11) << 1 | spread3(ordered(v.z) >> 11);
}

// StMaterial as 32-bit words (floats by their bits): the material as the kernels read it.
constexpr size_t kMaterialWords = sizeof(StMaterial) / sizeof(uint32_t);
static_assert(sizeof(StMaterial) % sizeof(uint32_t) == 0);

}  // namespace

std::vector<uint32_t> key_ids(const Scene& sc) {
  const size_t n = sc.triangle_count();
  if (sc.positions.size() != 3 * n || sc.normals.size() != 3 * n)
    throw Error(sc.source + ": key_ids: the scene has " + std::to_string(n) + " triangles but " +
                std::to_string(sc.positions.size()) + " positions and " + std::to_string(sc.normals.size()) +
                " normals (want 3 per triangle)");
  if (n >= ST_MAX_KEY_IDS)
    throw Error(sc.source + ": " + std::to_string(n) + " triangles; key ids allow at most " +
                std::to_string(ST_MAX_KEY_IDS - 1));
  for (uint32_t m : sc.triangle_material)
    if (m >= sc.materials.size())
      throw Error(sc.source + ": a triangle refers to material " + std::to_string(m) + " of " +
                  std::to_string(sc.materials.size()));

  // Materials by content: equal parameters (whatever their names or indices) get one class, and
  // classes are numbered in the materials' lexicographic order of words.
  const size_t nm = sc.materials.size();
  std::vector<std::array<uint32_t, kMaterialWords>> words(nm);
  for (size_t i = 0; i < nm; ++i) {
    StMaterial d = detail::device_material(sc.materials[i]);
    std::memcpy(words[i].data(), &d, sizeof d);
  }
  std::vector<uint32_t> by_content(nm), material_class(nm, 0);
  std::iota(by_content.begin(), by_content.end(), 0u);
  std::sort(by_content.begin(), by_content.end(), [&](uint32_t a, uint32_t b) {
    return words[a] != words[b] ? words[a] < words[b] : a < b;
  });
  for (size_t i = 1; i < nm; ++i)
    material_class[by_content[i]] =
        material_class[by_content[i - 1]] + (words[by_content[i]] != words[by_content[i - 1]] ? 1u : 0u);

  // Triangles by (vertex 0's Morton code, positions, normals, material class, texture coordinates,
  // index); the code
  // travels with the index so that most comparisons stay in the array being sorted.
  struct Item {
    uint64_t head;
    uint32_t t;
  };
  std::vector<Item> items(n);
  for (size_t t = 0; t < n; ++t) items[t] = {morton(sc.positions[3 * t]), uint32_t(t)};
  std::sort(items.begin(), items.end(), [&](const Item& a, const Item& b) {
    if (a.head != b.head) return a.head < b.head;
    size_t i = a.t, j = b.t;
    if (int c = compare_vertices(&sc.positions[3 * i], &sc.positions[3 * j])) return c < 0;
    if (int c = compare_vertices(&sc.normals[3 * i], &sc.normals[3 * j])) return c < 0;
    uint32_t mi = material_class[sc.triangle_material[i]], mj = material_class[sc.triangle_material[j]];
    if (mi != mj) return mi < mj;
    if (!sc.uvs.empty())
      for (size_t k = 0; k < 3; ++k) {
        const Vec2 &p = sc.uvs[3 * i + k], &q = sc.uvs[3 * j + k];
        if (bits(p.x) != bits(q.x)) return bits(p.x) < bits(q.x);
        if (bits(p.y) != bits(q.y)) return bits(p.y) < bits(q.y);
      }
    return a.t < b.t;  // identical in everything the kernels read: identical fragments
  });
  std::vector<uint32_t> id(n);
  for (size_t r = 0; r < n; ++r) id[items[r].t] = uint32_t(r);
  return id;
}

}  // namespace strata
