// strata — the OpenCL runtime: device selection, checked calls, the program cache and named,
// profiled kernel launches. Everything OpenCL in strata goes through here.
#pragma once

#include <CL/opencl.hpp>

#include <cstdint>
#include <map>
#include <memory>
#include <string>
#include <string_view>
#include <utility>
#include <algorithm>
#include <vector>

#include "strata/error.hpp"
#include "strata/types.hpp"

namespace strata::detail {

const char* cl_error_name(cl_int code);

// Throws strata::Error "CALL failed: CL_ERROR_NAME (code)" unless code is CL_SUCCESS.
void cl_check(cl_int code, const char* call);
#define STRATA_CL_CHECK(expr) ::strata::detail::cl_check((expr), #expr)

std::string_view embedded_kernel(std::string_view name);

// All of strata's kernels as one program source, `#include "..."` lines expanded.
std::string kernel_source();

// Builds `source` for `device` with `options`, once per (device, driver, options, source hash)
// in this process: later calls load the binary. Throws strata::Error with the options and the
// build log on failure.
cl::Program build_program(cl::Context& context, cl::Device& device, const std::string& source,
                          const std::string& options, const std::string& device_name);

// The program's build log on `device` (trailing newlines and NULs removed).
std::string build_log(const cl::Program& program, const cl::Device& device);

// How many programs this process compiled from source (cache misses of build_program).
uint64_t programs_compiled_from_source();

// One kernel's accumulated device time in the current frame.
struct StageClock {
  std::string name;
  std::vector<cl::Event> events;
};

class Runtime {
 public:
  // `row_width`: the kernels' row width, 8 or 16 (0: STRATA_VECTOR_WIDTH, else the device's).
  explicit Runtime(const std::string& device_spec, int row_width = 0);
  // Lives inside the host's OpenCL objects (retained, released with the Runtime). A null queue
  // makes strata its own in-order profiling queue on (context, device).
  Runtime(cl_context context, cl_device_id device, cl_command_queue queue);

  const DeviceInfo& info() const { return info_; }
  cl::Context& context() { return context_; }
  cl::CommandQueue& queue() { return queue_; }
  cl::Device& device() { return device_; }

  // The program of all embedded kernels, built on first use through build_program (one
  // compile per device in a process); PoCL's kernel cache (POCL_CACHE_DIR, default
  // ~/.cache/pocl) makes later processes fast too.
  cl::Kernel kernel(const std::string& name);
  // Which of the two programs kernel() takes its kernels from: the plain one, or the tint
  // variant built with -DST_TINT=1 (coloured transmission: compositing per channel, fragments
  // that carry their transmittance). Each is built on its first use; a scene without a tinted
  // material never builds the variant.
  void use_tint(bool tint) { tint_ = tint; }
  bool tint() const { return tint_; }
  double build_ms() const { return build_ms_; }
  // Program builds (from source or binary) and host-to-device bytes written through write()
  // since the Runtime was made: frames report their differences.
  uint64_t program_builds() const { return program_builds_; }
  uint64_t uploaded_bytes() const { return uploaded_bytes_; }
  // A blocking write of host data, counted in uploaded_bytes().
  void write(cl::Buffer& buffer, size_t offset, size_t bytes, const void* data, const char* what);
  bool profiling() const { return profiling_; }

  // Launches a 1-D kernel named `stage` over `global` work-items in groups of `local`
  // (0 lets the runtime choose); its profiling event is kept until take_stage_times().
  void launch(const std::string& stage, cl::Kernel& k, size_t global, size_t local);

  // Device time per stage since the last call (waits for the queue).
  std::vector<StageTiming> take_stage_times();

  // A new read-write device buffer of `bytes`, counted in device_bytes() until release(bytes);
  // DeviceBuffer is its one user.
  cl::Buffer allocate(size_t bytes, const char* what);
  void release(size_t bytes) { device_bytes_ -= bytes; }
  size_t device_bytes() const { return device_bytes_; }
  size_t peak_device_bytes() const { return peak_device_bytes_; }

 private:
  void build_program();

  DeviceInfo info_;
  cl::Device device_;
  cl::Context context_;
  cl::CommandQueue queue_;
  cl::Program program_[2];  // plain, tint variant
  bool built_[2] = {false, false};
  bool tint_ = false;
  bool profiling_ = true;
  double build_ms_ = 0;
  uint64_t program_builds_ = 0;
  uint64_t uploaded_bytes_ = 0;
  std::map<std::string, cl::Kernel> kernels_[2];
  std::vector<StageClock> stages_;
  size_t device_bytes_ = 0;
  size_t peak_device_bytes_ = 0;
};

// A device buffer a frame writes and later frames reuse: grown (its contents dropped) only when a
// frame needs more than it has. Each has one owner (the pipeline, a method, the reflections),
// which names it by a member, not by a string.
class DeviceBuffer {
 public:
  explicit DeviceBuffer(const char* what) : what_(what) {}
  ~DeviceBuffer() {
    if (rt_) rt_->release(bytes_);
  }
  DeviceBuffer(const DeviceBuffer&) = delete;
  DeviceBuffer& operator=(const DeviceBuffer&) = delete;
  DeviceBuffer(DeviceBuffer&& o) noexcept
      : what_(o.what_), rt_(std::exchange(o.rt_, nullptr)), buffer_(std::move(o.buffer_)), bytes_(std::exchange(o.bytes_, 0)) {}

  // At least `bytes` (16 at least), allocated on `rt`.
  cl::Buffer& ensure(Runtime& rt, size_t bytes) {
    bytes = std::max<size_t>(bytes, 16);
    if (bytes_ < bytes) {
      if (rt_) rt_->release(bytes_);
      buffer_ = cl::Buffer();  // release before allocating the larger one
      bytes_ = 0;              // so that a failed allocation leaves no stale size behind
      buffer_ = rt.allocate(bytes, what_);
      rt_ = &rt;
      bytes_ = bytes;
    }
    return buffer_;
  }
  // The buffer as an earlier ensure() left it (a 16-byte one if none did).
  cl::Buffer& get(Runtime& rt) { return ensure(rt, 0); }
  size_t bytes() const { return bytes_; }

 private:
  const char* what_;
  Runtime* rt_ = nullptr;
  cl::Buffer buffer_;
  size_t bytes_ = 0;
};

// Sets kernel arguments in order from index `first`, checking each.
template <typename... Args>
void set_args_from(cl::Kernel& k, cl_uint first, const Args&... args) {
  cl_uint i = first;
  (cl_check(k.setArg(i++, args), "clSetKernelArg"), ...);
}
template <typename... Args>
void set_args(cl::Kernel& k, const Args&... args) {
  set_args_from(k, 0, args...);
}

}  // namespace strata::detail
