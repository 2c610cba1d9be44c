// The one place the bench goes below the public API: the bound is a bare kernel launch, which
// the Renderer does not offer, so it runs the library's own stream_blend through the Context's
// runtime (the launch machinery every strata frame uses).
#include "streaming_bound.hpp"

#include <vector>

#include "runtime.hpp"

namespace strata::bench {

StreamingBound measure_streaming_bound(Context& ctx, int width, int height, int layers, int repeats) {
  detail::Runtime& rt = ctx.runtime();
  const cl_uint pixels = cl_uint(width) * cl_uint(height), n = cl_uint(layers);
  std::vector<float> data(size_t(pixels) * n * 4, 0.25f);
  cl_int err = CL_SUCCESS;
  cl::Buffer in(rt.context(), CL_MEM_READ_ONLY | CL_MEM_COPY_HOST_PTR, data.size() * sizeof(float), data.data(), &err);
  detail::cl_check(err, "clCreateBuffer(streaming bound layers)");
  cl::Buffer out(rt.context(), CL_MEM_WRITE_ONLY, size_t(pixels) * 16, nullptr, &err);
  detail::cl_check(err, "clCreateBuffer(streaming bound image)");
  cl::Kernel k = rt.kernel("stream_blend");
  detail::set_args(k, in, pixels, n, cl_float4{{0, 0, 0, 1}}, out);
  rt.take_stage_times();  // nothing of an earlier frame may count here
  std::vector<double> ms;
  for (int i = 0; i <= repeats; ++i) {
    rt.launch("bench.stream_blend", k, pixels, 64);
    auto st = rt.take_stage_times();
    if (i > 0 && !st.empty()) ms.push_back(st[0].ms);
  }
  StreamingBound b;
  b.pixels = int(pixels);
  b.layers = layers;
  b.repeats = repeats;
  b.ms = summarize(ms);
  b.fragments_per_second = double(pixels) * n / (b.ms.median * 1e-3);
  return b;
}

}  // namespace strata::bench
