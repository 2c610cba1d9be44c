// The one place the bench goes below the public API: the bound is a bare kernel launch, which
// the Renderer does not offer. Its kernel is the bench's own (bench/kernels/stream_blend.cl,
// embedded at build time), built as a small program of its own and launched through the
// Context's runtime (host/context_access.hpp: the program cache and profiled launches every strata frame uses).
#include "streaming_bound.hpp"

#include <vector>

#include "context_access.hpp"
#include "runtime.hpp"
#include "stream_blend_cl.hpp"
#include "strata/error.hpp"

namespace strata::bench {

struct StreamingBoundProbe::Impl {
  detail::Runtime& rt;
  cl::Buffer in, out;
  cl::Kernel kernel;  // keeps its program alive
};

StreamingBoundProbe::StreamingBoundProbe(Context& ctx, int width, int height, int layers)
    : pixels_(width * height), layers_(layers) {
  detail::Runtime& rt = detail::runtime_of(ctx);
  const cl_uint pixels = cl_uint(pixels_), n = cl_uint(layers_);
  std::vector<float> data(size_t(pixels) * n * 4, 0.25f);
  cl_int err = CL_SUCCESS;
  cl::Buffer in(rt.context(), CL_MEM_READ_ONLY | CL_MEM_COPY_HOST_PTR, data.size() * sizeof(float), data.data(), &err);
  detail::cl_check(err, "clCreateBuffer(streaming bound layers)");
  cl::Buffer out(rt.context(), CL_MEM_WRITE_ONLY, size_t(pixels) * 16, nullptr, &err);
  detail::cl_check(err, "clCreateBuffer(streaming bound image)");
  // The library's build options, so the bound is compiled as strata's kernels are.
  cl::Program program = detail::build_program(rt.context(), rt.device(), kStreamBlendSource, "-cl-std=CL1.2",
                                              rt.info().name);
  cl::Kernel k(program, "stream_blend", &err);
  detail::cl_check(err, "clCreateKernel(stream_blend)");
  detail::set_args(k, in, pixels, n, cl_float4{{0, 0, 0, 1}}, out);
  impl_.reset(new Impl{rt, in, out, k});
}

StreamingBoundProbe::~StreamingBoundProbe() = default;

double StreamingBoundProbe::launch_ms() {
  impl_->rt.take_stage_times();  // nothing of an earlier frame may count here
  impl_->rt.launch("bench.stream_blend", impl_->kernel, size_t(pixels_), 64);
  auto st = impl_->rt.take_stage_times();
  if (st.empty()) throw Error("internal: the streaming bound's launch has no timing", ErrorKind::Internal);
  return st[0].ms;
}

StreamingBound measure_streaming_bound(StreamingBoundProbe& probe, int repeats) {
  std::vector<double> ms;
  for (int i = 0; i <= repeats; ++i) {
    double t = probe.launch_ms();
    if (i > 0) ms.push_back(t);
  }
  StreamingBound b;
  b.pixels = probe.pixels();
  b.layers = probe.layers();
  b.repeats = repeats;
  b.ms = summarize(ms);
  b.fragments_per_second = probe.fragments_per_second(b.ms.median);
  return b;
}

}  // namespace strata::bench
