// strata/opencl.hpp must not change the includer's OpenCL target: this file includes it first,
// with no CL_TARGET_OPENCL_VERSION of its own (CMakeLists.txt builds it without one), so the
// OpenCL headers' default (3.0) applies and clCreateCommandQueueWithProperties, an OpenCL 2.0
// function, is declared. If the header set the target to 1.2, this file would not compile.
#include <strata/opencl.hpp>

#include <CL/cl.h>
#include <strata/error.hpp>

#include <cstdio>

#include "opencl_target.hpp"

int render_on_queue_with_properties(cl_device_id device) {
  cl_int err = CL_SUCCESS;
  cl_context context = clCreateContext(nullptr, 1, &device, nullptr, nullptr, &err);
  if (err != CL_SUCCESS) {
    std::fprintf(stderr, "consumer: clCreateContext failed (%d)\n", err);
    return 1;
  }
  const cl_queue_properties props[] = {CL_QUEUE_PROPERTIES, CL_QUEUE_PROFILING_ENABLE, 0};
  cl_command_queue queue = clCreateCommandQueueWithProperties(context, device, props, &err);
  if (err != CL_SUCCESS) {
    std::fprintf(stderr, "consumer: clCreateCommandQueueWithProperties failed (%d)\n", err);
    clReleaseContext(context);
    return 1;
  }
  int rc = 0;
  try {
    strata::Context ctx(strata::OpenCLHandles{context, device, queue});
    strata::Renderer renderer(ctx, strata::default_scene());
    strata::RenderOptions options;
    options.width = 32;
    options.height = 24;
    strata::Frame f = renderer.render(options);
    if (f.image.width != 32 || f.stats.fragments == 0) {
      std::fprintf(stderr, "consumer: empty frame on a clCreateCommandQueueWithProperties queue\n");
      rc = 1;
    }
  } catch (const strata::Error& e) {
    std::fprintf(stderr, "consumer: %s\n", e.what());
    rc = 1;
  }
  clReleaseCommandQueue(queue);
  clReleaseContext(context);
  return rc;
}
