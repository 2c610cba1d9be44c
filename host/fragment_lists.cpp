// strata — per-pixel fragment lists (fragment_lists.hpp).
#include "fragment_lists.hpp"

#include <algorithm>

namespace strata::detail {

namespace {
// key + premultiplied RGBA, and in the tint variant its transmittance (kernels/common.cl)
uint64_t fragment_bytes(const Runtime& rt) { return sizeof(uint64_t) + (rt.tint() ? 8 : 4) * sizeof(float); }
constexpr uint32_t kMaxSlots = 64;  // enough to balance the threads; more only costs memory
}  // namespace

Error budget_below_a_tile(uint64_t memory_budget) {
  return Error("memory budget of " + std::to_string(memory_budget) + " bytes is below one tile's fragments",
               ErrorKind::OutOfResources);
}

void record_coverage(FrameStats& s, const Pipeline::Coverage& c) {
  s.fragments = c.fragments;
  s.max_depth_complexity = c.max_depth_complexity;
  s.mean_depth_complexity = c.covered_pixels ? double(c.fragments) / double(c.covered_pixels) : 0.0;
}

Pipeline::Coverage FragmentLists::count(const Pipeline::Geometry& g, std::vector<uint32_t>& tile_frag_start,
                                        bool only_flagged) {
  Runtime& rt = p_.runtime();
  cl::Buffer& pixel_count = pixel_count_.ensure(rt, g.pixels() * sizeof(uint32_t));
  cl::Buffer& tile_count = tile_count_.ensure(rt, size_t(g.tiles) * sizeof(uint32_t));
  cl::Buffer& start = tile_start_.ensure(rt, (size_t(g.tiles) + 1) * sizeof(uint32_t));
  cl::Kernel k = rt.kernel("raster_count");
  set_args(k, p_.setup_records(), p_.bins(), p_.tile_start(), g.tiles_x, g.width, g.height,
           pixel_count, tile_count, p_.tile_stats(g), cl_uint(only_flagged), cl_int(p_.sampling().sample_x),
           cl_int(p_.sampling().sample_y));
  rt.launch("raster.count", k, g.tiles, kLocalTile);
  uint64_t fragments = p_.scan("frag.scan", tile_count, g.tiles, start);
  tile_frag_start.resize(size_t(g.tiles) + 1);
  cl_check(rt.queue().enqueueReadBuffer(start, CL_TRUE, 0, tile_frag_start.size() * 4, tile_frag_start.data()),
           "clEnqueueReadBuffer(fragment tile starts)");
  Pipeline::TileResults r = p_.tile_results(g);
  // per-tile sums are exact; the device scan is 32-bit
  const uint64_t listed = only_flagged ? r.flagged_fragments : r.coverage.fragments;
  if (listed != fragments)
    throw Error(std::string(only_flagged ? "the tiles of more than " + std::to_string(ST_TILE_SORT_MAX) + " triangles have "
                                         : "the frame has ") +
                    std::to_string(listed) + " fragments, more than the fragment lists' 2^32",
                ErrorKind::OutOfResources);
  return r.coverage;
}

void FragmentLists::fill(const Pipeline::Geometry& g, uint32_t fragments) {
  Runtime& rt = p_.runtime();
  cl::Kernel k = rt.kernel("raster_fill");
  cl_uint i = p_.set_tile_args(k, g);
  set_args_from(k, i, pixel_count_.get(rt), tile_start_.get(rt), pixel_offset_.ensure(rt, g.pixels() * sizeof(uint32_t)),
                key_.ensure(rt, size_t(fragments) * sizeof(uint64_t)),
                color_.ensure(rt, size_t(fragments) * sizeof(cl_float4) * (rt.tint() ? 2 : 1)),
                cl_int(p_.sampling().sample_x), cl_int(p_.sampling().sample_y));
  rt.launch("raster.fill", k, g.tiles, kLocalTile);
}

bool FragmentLists::composite(const Pipeline::Geometry& g, const Order& order, uint64_t memory_budget, FrameStats& s,
                              bool only_flagged) {
  std::vector<uint32_t> start;
  record_coverage(s, count(g, start, only_flagged));
  s.passes = 2;  // count, fill
  s.layers = s.max_depth_complexity;
  uint64_t capacity = 0;
  for (uint32_t t = 0; t < g.tiles; ++t) capacity = std::max<uint64_t>(capacity, start[t + 1] - start[t]);
  capacity = std::max<uint64_t>(capacity, 1);
  uint64_t slots = std::min<uint64_t>(kMaxSlots, g.tiles);
  const uint64_t frag_bytes = fragment_bytes(p_.runtime());
  if (memory_budget) slots = std::min<uint64_t>(slots, memory_budget / (capacity * frag_bytes));
  if (slots == 0) return false;
  run_composite(g, uint32_t(slots), uint32_t(capacity), order, only_flagged);
  s.tile_slots = uint32_t(slots);
  s.fragment_bytes = slots * capacity * frag_bytes;
  return true;
}

void FragmentLists::run_composite(const Pipeline::Geometry& g, uint32_t slots, uint32_t capacity, const Order& order,
                                  bool only_flagged) {
  Runtime& rt = p_.runtime();
  const size_t scratch = size_t(slots) * capacity;
  const std::vector<uint64_t>* table = order.table;
  cl::Buffer& order_buf = order_.ensure(rt, table ? table->size() * sizeof(uint64_t) : 0);
  if (table)  // blocking: the caller's table may be gone before the queue gets to a deferred copy
    cl_check(rt.queue().enqueueWriteBuffer(order_buf, CL_TRUE, 0, table->size() * sizeof(uint64_t), table->data()),
             "clEnqueueWriteBuffer(draw order)");
  const Pieces* pieces = table ? order.pieces : nullptr;
  const cl_uint mode = table ? (pieces ? ST_ORDER_PIECE : ST_ORDER_TABLE) : ST_ORDER_KEY;
  const std::vector<uint8_t>* sides = pieces ? pieces->eye_front : nullptr;
  cl::Buffer& eye_front = eye_front_.ensure(rt, sides ? sides->size() : 0);
  if (sides && !sides->empty())  // blocking, as the table
    cl_check(rt.queue().enqueueWriteBuffer(eye_front, CL_TRUE, 0, sides->size(), sides->data()),
             "clEnqueueWriteBuffer(bsp eye sides)");
  cl::Kernel k = rt.kernel("raster_composite");
  cl_uint i = p_.set_tile_args(k, g);
  set_args_from(k, i, pixel_count_.get(rt), g.tiles, slots, capacity, key_.ensure(rt, scratch * sizeof(uint64_t)),
                color_.ensure(rt, scratch * sizeof(cl_float4) * (rt.tint() ? 2 : 1)),
                pieces ? piece_.ensure(rt, scratch * sizeof(uint32_t)) : p_.unused(), mode, order_buf,
                p_.key_flags(), pieces ? *pieces->root : p_.unused(), pieces ? *pieces->decisions : p_.unused(),
                pieces ? *pieces->candidates : p_.unused(), eye_front, p_.device_scene().key_ids_buffer(),
                p_.setup_offsets(), p_.background(), p_.image(g), cl_uint(only_flagged), cl_int(p_.sampling().sample_x),
                cl_int(p_.sampling().sample_y), cl_uint(p_.sampling().sample_index), cl_uint(p_.sampling().sample_count),
                p_.tile_stats(g));
  rt.launch("raster.composite", k, slots, kLocalTile);
}

}  // namespace strata::detail
