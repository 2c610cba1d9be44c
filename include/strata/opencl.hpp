// strata — living inside an OpenCL application.
//
// A host that already owns an OpenCL context hands it to strata, renders, and takes the image
// as a cl_mem for its own kernels, without a copy through host memory:
//
//   strata::Context ctx(strata::OpenCLHandles{my_context, my_device, my_queue});
//   strata::Renderer r(ctx, scene);
//   r.render({.method = strata::Method::abuffer, .read_back = false});
//   strata::DeviceImage img = r.device_image();   // img.buffer: float RGBA, premultiplied
//   clEnqueueNDRangeKernel(my_queue, my_kernel_reading(img.buffer), ...);
//
// This is the one public header with OpenCL types (the C API's, from <CL/cl.h>), chosen so that
// the rest of the API stays usable without OpenCL headers.
#pragma once

// This header leaves the host's OpenCL target alone: it does not define
// CL_TARGET_OPENCL_VERSION, so the includer's own (set before any OpenCL header, usually on the
// command line) or else the OpenCL headers' default (3.0, with their note that it is not set)
// applies, whether this header comes before <CL/cl.h> or after it. It needs nothing beyond
// OpenCL 1.0: the types cl_context, cl_device_id, cl_command_queue and cl_mem. (strata's kernels
// are OpenCL C 1.2, whatever the host's target.)
#include <CL/cl.h>

#include <cstddef>

#include "strata/renderer.hpp"

namespace strata {

// The host's OpenCL objects. strata retains each one (clRetain*) for the Context's lifetime and
// releases it after; the host keeps its own references.
//
// - `context` and `device` are required; `device` must be a device of `context`, and should be
//   an OpenCL 1.2 device (strata's kernels are OpenCL C 1.2).
// - `queue` may be null: strata then makes its own in-order queue with profiling on (context,
//   device). A host queue must be in-order and on `device`; strata enqueues its work on it, and
//   every Renderer call returns only after that work has finished (clFinish), so the host may use
//   the results on any queue of the context afterwards. Without CL_QUEUE_PROFILING_ENABLE on the
//   host's queue, FrameStats::stages count launches but report 0 ms.
//
// Throws ErrorKind::BadInput for null or mismatched handles, an out-of-order queue; Device when
// an OpenCL query fails.
struct OpenCLHandles {
  cl_context context = nullptr;
  cl_device_id device = nullptr;
  cl_command_queue queue = nullptr;
};

// A frame's image in device memory: width·height texels of 4 floats (linear RGBA, premultiplied
// alpha), row-major from the top row, `row_pitch` bytes apart (width·16), starting at byte 0 of
// `buffer`. The buffer may be larger than the image (strata reuses and grows its buffers).
//
// The buffer belongs to the Context: it is valid, and holds this image, until the next render()
// or fragments() call of any Renderer of that Context. Retain it (clRetainMemObject) to keep the
// object alive longer; copy it to keep the texels. Renderer::device_image() throws BadInput
// before the first frame.
struct DeviceImage {
  cl_mem buffer = nullptr;
  int width = 0;
  int height = 0;
  size_t row_pitch = 0;
};

}  // namespace strata
