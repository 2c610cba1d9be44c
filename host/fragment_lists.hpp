// strata — per-pixel fragment lists (kernels/fragments.cl): a count pass, then each tile's
// fragments filled into a scratch and composited per pixel in an order — by the depth key (the
// exact method's crowded tiles), by a draw-order table (the painter's methods) or by BSP pieces.
// Also the fill of the whole frame that Renderer::fragments reads back.
#pragma once

#include <cstdint>
#include <vector>

#include "pipeline.hpp"
#include "strata/renderer.hpp"

namespace strata::detail {

class FragmentLists {
 public:
  explicit FragmentLists(Pipeline& p) : p_(p) {}

  // The count pass: each pixel's and each tile's fragments, and each tile's first fragment
  // (`tile_frag_start`, read back). With `only_flagged`, only the tiles the exact pass left to
  // the lists (the others count 0 and keep its statistics); the coverage returned is still the
  // whole frame's. Throws OutOfResources past 2^32 fragments.
  Pipeline::Coverage count(const Pipeline::Geometry& g, std::vector<uint32_t>& tile_frag_start,
                           bool only_flagged = false);

  // The whole frame's fragments at their scanned offsets, for reading back (after count).
  void fill(const Pipeline::Geometry& g, uint32_t fragments);
  cl::Buffer& pixel_counts() { return pixel_count_.get(p_.runtime()); }
  cl::Buffer& pixel_offsets() { return pixel_offset_.get(p_.runtime()); }
  cl::Buffer& keys() { return key_.get(p_.runtime()); }
  cl::Buffer& colors() { return color_.get(p_.runtime()); }

  // The BSP tree's device data, for compositing by pieces (host/methods/bsp.cpp).
  struct Pieces {
    const cl::Buffer* root;                 // per source triangle: a piece or its first decision
    const cl::Buffer* decisions;            // StBspDecision
    const cl::Buffer* candidates;           // scene triangles, as the decisions list them
    const std::vector<uint8_t>* eye_front;  // per BSP node, this view: the eye on its front side
  };
  // The order a pixel's fragments are composited in (kernels/blend.cl order_of).
  struct Order {
    const std::vector<uint64_t>* table = nullptr;  // null: the depth key (ST_ORDER_KEY)
    const Pieces* pieces = nullptr;                // with a table: by table[piece] (ST_ORDER_PIECE),
                                                   // else table[2·key id + back_facing] (ST_ORDER_TABLE)
  };

  // Counts, then composites every tile (or only the flagged ones) into the pipeline's image in
  // one pass of up to 64 work-items, each with a scratch for the largest tile's fragments; fewer
  // within `memory_budget` bytes (0: none). Fills the statistics it measures (fragments, depth
  // complexity, passes 2, layers, tile_slots, fragment_bytes). Returns false, having composited
  // nothing, when one tile alone exceeds the budget.
  bool composite(const Pipeline::Geometry& g, const Order& order, uint64_t memory_budget, FrameStats& s,
                 bool only_flagged = false);

 private:
  void run_composite(const Pipeline::Geometry& g, uint32_t slots, uint32_t capacity, const Order& order,
                     bool only_flagged);

  Pipeline& p_;
  DeviceBuffer pixel_count_{"fragments per pixel"}, pixel_offset_{"fragment offsets"},
      tile_count_{"fragments per tile"}, tile_start_{"fragment tile starts"}, key_{"fragment keys"},
      color_{"fragment colours"}, piece_{"fragment pieces"}, order_{"draw order"}, eye_front_{"bsp eye sides"};
};

// The error of a method that cannot do without the fragment lists when composite() returned false.
Error budget_below_a_tile(uint64_t memory_budget);

// FrameStats' fragment counts from a pass's coverage.
void record_coverage(FrameStats& s, const Pipeline::Coverage& c);

}  // namespace strata::detail
