#include "runtime.hpp"

#include <algorithm>
#include <cctype>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <functional>
#include <mutex>
#include <set>
#include <sstream>

namespace strata::detail {

const char* cl_error_name(cl_int code) {
  switch (code) {
#define E(x) \
  case x: return #x;
    E(CL_SUCCESS) E(CL_DEVICE_NOT_FOUND) E(CL_DEVICE_NOT_AVAILABLE) E(CL_COMPILER_NOT_AVAILABLE)
    E(CL_MEM_OBJECT_ALLOCATION_FAILURE) E(CL_OUT_OF_RESOURCES) E(CL_OUT_OF_HOST_MEMORY)
    E(CL_PROFILING_INFO_NOT_AVAILABLE) E(CL_MEM_COPY_OVERLAP) E(CL_IMAGE_FORMAT_MISMATCH)
    E(CL_IMAGE_FORMAT_NOT_SUPPORTED) E(CL_BUILD_PROGRAM_FAILURE) E(CL_MAP_FAILURE)
    E(CL_MISALIGNED_SUB_BUFFER_OFFSET) E(CL_EXEC_STATUS_ERROR_FOR_EVENTS_IN_WAIT_LIST)
    E(CL_COMPILE_PROGRAM_FAILURE) E(CL_LINKER_NOT_AVAILABLE) E(CL_LINK_PROGRAM_FAILURE)
    E(CL_DEVICE_PARTITION_FAILED) E(CL_KERNEL_ARG_INFO_NOT_AVAILABLE) E(CL_INVALID_VALUE)
    E(CL_INVALID_DEVICE_TYPE) E(CL_INVALID_PLATFORM) E(CL_INVALID_DEVICE) E(CL_INVALID_CONTEXT)
    E(CL_INVALID_QUEUE_PROPERTIES) E(CL_INVALID_COMMAND_QUEUE) E(CL_INVALID_HOST_PTR)
    E(CL_INVALID_MEM_OBJECT) E(CL_INVALID_IMAGE_FORMAT_DESCRIPTOR) E(CL_INVALID_IMAGE_SIZE)
    E(CL_INVALID_SAMPLER) E(CL_INVALID_BINARY) E(CL_INVALID_BUILD_OPTIONS) E(CL_INVALID_PROGRAM)
    E(CL_INVALID_PROGRAM_EXECUTABLE) E(CL_INVALID_KERNEL_NAME) E(CL_INVALID_KERNEL_DEFINITION)
    E(CL_INVALID_KERNEL) E(CL_INVALID_ARG_INDEX) E(CL_INVALID_ARG_VALUE) E(CL_INVALID_ARG_SIZE)
    E(CL_INVALID_KERNEL_ARGS) E(CL_INVALID_WORK_DIMENSION) E(CL_INVALID_WORK_GROUP_SIZE)
    E(CL_INVALID_WORK_ITEM_SIZE) E(CL_INVALID_GLOBAL_OFFSET) E(CL_INVALID_EVENT_WAIT_LIST)
    E(CL_INVALID_EVENT) E(CL_INVALID_OPERATION) E(CL_INVALID_GL_OBJECT) E(CL_INVALID_BUFFER_SIZE)
    E(CL_INVALID_MIP_LEVEL) E(CL_INVALID_GLOBAL_WORK_SIZE) E(CL_INVALID_PROPERTY)
    E(CL_INVALID_IMAGE_DESCRIPTOR) E(CL_INVALID_COMPILER_OPTIONS) E(CL_INVALID_LINKER_OPTIONS)
    E(CL_INVALID_DEVICE_PARTITION_COUNT)
#undef E
    case -1001: return "CL_PLATFORM_NOT_FOUND_KHR";
    default: return "unknown OpenCL error";
  }
}

void cl_check(cl_int code, const char* call) {
  if (code == CL_SUCCESS) return;
  std::ostringstream s;
  s << call << " failed: " << cl_error_name(code) << " (" << code << ")";
  bool resources = code == CL_OUT_OF_RESOURCES || code == CL_OUT_OF_HOST_MEMORY ||
                   code == CL_MEM_OBJECT_ALLOCATION_FAILURE || code == CL_INVALID_BUFFER_SIZE;
  throw Error(s.str(), resources ? ErrorKind::OutOfResources : ErrorKind::Device);
}

namespace {

std::string lower(std::string s) {
  std::transform(s.begin(), s.end(), s.begin(), [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return s;
}

std::vector<cl::Platform> platforms_or_throw() {
  std::vector<cl::Platform> platforms;
  cl_int err = cl::Platform::get(&platforms);
  if (err == -1001 || (err == CL_SUCCESS && platforms.empty()))
    throw Error("no OpenCL platform found: install PoCL's CPU device (apt-get install pocl-opencl-icd)",
                ErrorKind::Device);
  cl_check(err, "clGetPlatformIDs");
  return platforms;
}

DeviceInfo describe(const cl::Platform& p, const cl::Device& d, int pi, int di) {
  DeviceInfo info;
  info.platform_index = pi;
  info.device_index = di;
  info.platform = p.getInfo<CL_PLATFORM_NAME>();
  info.name = d.getInfo<CL_DEVICE_NAME>();
  info.version = d.getInfo<CL_DEVICE_VERSION>();
  info.driver = d.getInfo<CL_DRIVER_VERSION>();
  cl_device_type t = d.getInfo<CL_DEVICE_TYPE>();
  info.type = (t & CL_DEVICE_TYPE_CPU) ? "cpu" : (t & CL_DEVICE_TYPE_GPU) ? "gpu"
            : (t & CL_DEVICE_TYPE_ACCELERATOR) ? "accelerator" : "other";
  info.compute_units = d.getInfo<CL_DEVICE_MAX_COMPUTE_UNITS>();
  info.global_memory = d.getInfo<CL_DEVICE_GLOBAL_MEM_SIZE>();
  info.max_allocation = d.getInfo<CL_DEVICE_MAX_MEM_ALLOC_SIZE>();
  info.native_float_width = d.getInfo<CL_DEVICE_NATIVE_VECTOR_WIDTH_FLOAT>();
  // strip trailing NULs some drivers leave in strings
  for (std::string* s : {&info.platform, &info.name, &info.version, &info.driver})
    while (!s->empty() && s->back() == '\0') s->pop_back();
  return info;
}

struct Found {
  cl::Platform platform;
  cl::Device device;
  DeviceInfo info;
};

std::vector<Found> all_devices() {
  std::vector<Found> out;
  auto platforms = platforms_or_throw();
  for (size_t pi = 0; pi < platforms.size(); ++pi) {
    std::vector<cl::Device> devices;
    cl_int err = platforms[pi].getDevices(CL_DEVICE_TYPE_ALL, &devices);
    if (err == CL_DEVICE_NOT_FOUND) continue;
    cl_check(err, "clGetDeviceIDs");
    for (size_t di = 0; di < devices.size(); ++di)
      out.push_back({platforms[pi], devices[di], describe(platforms[pi], devices[di], int(pi), int(di))});
  }
  return out;
}

Found select_device(std::string spec) {
  if (spec.empty())
    if (const char* env = std::getenv("STRATA_DEVICE")) spec = env;
  auto devices = all_devices();
  if (devices.empty())
    throw Error("no OpenCL device found: install PoCL's CPU device (apt-get install pocl-opencl-icd)",
                ErrorKind::Device);
  if (spec.empty()) {
    for (auto& f : devices)
      if (lower(f.info.platform).find("portable computing language") != std::string::npos && f.info.type == "cpu")
        return f;
    for (auto& f : devices)
      if (f.info.type == "cpu") return f;
    return devices.front();
  }
  int p = -1, d = -1;
  char tail = 0;
  if (std::sscanf(spec.c_str(), "%d:%d%c", &p, &d, &tail) == 2) {
    for (auto& f : devices)
      if (f.info.platform_index == p && f.info.device_index == d) return f;
    throw Error("no OpenCL device " + spec + " (see `strata devices`)");
  }
  for (auto& f : devices)
    if (lower(f.info.name).find(lower(spec)) != std::string::npos ||
        lower(f.info.platform).find(lower(spec)) != std::string::npos)
      return f;
  throw Error("no OpenCL device matches '" + spec + "' (see `strata devices`)");
}

// Expands `#include "name"` lines from the embedded kernel files, each file once (but for
// templates, `*.inc.cl`, instantiated at every include), so kernels stay plain OpenCL C files
// that also compile on their own with -I kernels.
void expand(std::string_view name, std::set<std::string>& seen, std::string& out) {
  std::string base(name.substr(name.find_last_of('/') == std::string_view::npos ? 0 : name.find_last_of('/') + 1));
  const bool inc = base.size() > 7 && base.compare(base.size() - 7, 7, ".inc.cl") == 0;
  if (!seen.insert(base).second && !inc) return;
  std::string_view text = embedded_kernel(base);
  if (text.empty()) throw Error("internal: kernel file '" + base + "' is not embedded", ErrorKind::Internal);
  size_t pos = 0, line_no = 1;
  out += "#line 1 \"" + base + "\"\n";
  while (pos < text.size()) {
    size_t end = text.find('\n', pos);
    if (end == std::string_view::npos) end = text.size();
    std::string_view line = text.substr(pos, end - pos);
    std::string_view trimmed = line.substr(std::min(line.find_first_not_of(" \t"), line.size()));
    size_t a = trimmed.find('"'), b = trimmed.rfind('"');
    if (trimmed.substr(0, 8) == "#include" && a != std::string_view::npos && b > a) {
      expand(trimmed.substr(a + 1, b - a - 1), seen, out);
      out += "#line " + std::to_string(line_no + 1) + " \"" + base + "\"\n";
    } else {
      out.append(line);
      out += '\n';
    }
    pos = end + 1;
    ++line_no;
  }
}

// The program's files; each includes what it needs (once). Methods' kernels are in methods/.
const char* kKernelFiles[] = {"scan.cl",          "setup.cl",           "binning.cl",      "layer.cl",
                              "fragments.cl",     "methods/abuffer.cl", "methods/peel.cl", "methods/dual_peel.cl",
                              "methods/wboit.cl", "methods/kbuffer.cl", "methods/mboit.cl", "planar_reflection.cl", "envmap.cl",
                              "glossy.cl",        "resolve.cl"};
const char* kBuildOptions = "-cl-std=CL1.2";

// The kernels' row width (kernels/methods/abuffer.cl ST_ROW_W): `requested` if not 0, else the
// environment's STRATA_VECTOR_WIDTH, else 16 lanes on devices whose native float vectors are
// 16 wide (512-bit units) and 8 otherwise.
int choose_row_width(int requested, const DeviceInfo& info) {
  std::string from = "row width";
  if (requested == 0) {
    const char* env = std::getenv("STRATA_VECTOR_WIDTH");
    if (env && *env) {
      from = "STRATA_VECTOR_WIDTH";
      char* end = nullptr;
      long v = std::strtol(env, &end, 10);
      requested = (*end == '\0' && (v == 8 || v == 16)) ? int(v) : -1;
      if (requested < 0) throw Error("STRATA_VECTOR_WIDTH='" + std::string(env) + "': expected 8 or 16");
    }
  }
  if (requested == 0) return info.native_float_width >= 16 ? 16 : 8;
  if (requested != 8 && requested != 16)
    throw Error(from + " " + std::to_string(requested) + ": expected 8 or 16 (0: the device's)");
  return requested;
}

// The fragments the exact method holds back (kernels/methods/abuffer.cl ST_HOLD): the
// environment's STRATA_HOLD_BACK, else 2 at 16 lanes and 1 at 8.
int choose_held_back(int row_width) {
  const char* env = std::getenv("STRATA_HOLD_BACK");
  if (env && *env) {
    if ((env[0] == '0' || env[0] == '1' || env[0] == '2') && env[1] == '\0') return env[0] - '0';
    throw Error("STRATA_HOLD_BACK='" + std::string(env) + "': expected 0, 1 or 2");
  }
  return row_width >= 16 ? 2 : 1;
}

}  // namespace

Runtime::Runtime(const std::string& device_spec, int row_width) {
  Found f = select_device(device_spec);
  info_ = f.info;
  info_.row_width = choose_row_width(row_width, info_);
  info_.held_back = choose_held_back(info_.row_width);
  device_ = f.device;
  cl_int err = CL_SUCCESS;
  context_ = cl::Context(device_, nullptr, nullptr, nullptr, &err);
  cl_check(err, "clCreateContext");
  queue_ = cl::CommandQueue(context_, device_, CL_QUEUE_PROFILING_ENABLE, &err);
  cl_check(err, "clCreateCommandQueue");
}

Runtime::Runtime(cl_context context, cl_device_id device, cl_command_queue queue) {
  if (!context || !device) throw Error("an OpenCL context and device are required (got a null handle)");
  context_ = cl::Context(context, true);  // retained: the host keeps its own reference
  device_ = cl::Device(device, true);
  std::vector<cl::Device> devices;
  cl_check(context_.getInfo(CL_CONTEXT_DEVICES, &devices), "clGetContextInfo(CL_CONTEXT_DEVICES)");
  if (std::none_of(devices.begin(), devices.end(), [&](const cl::Device& d) { return d() == device; }))
    throw Error("the OpenCL device handed to strata is not a device of the handed context");
  cl::Platform platform(device_.getInfo<CL_DEVICE_PLATFORM>(), true);
  info_ = describe(platform, device_, -1, -1);
  info_.row_width = choose_row_width(0, info_);
  info_.held_back = choose_held_back(info_.row_width);
  // Number it as `strata devices` does, when the platform's device list has it.
  auto platforms = platforms_or_throw();
  for (size_t pi = 0; pi < platforms.size(); ++pi) {
    if (platforms[pi]() != platform()) continue;
    std::vector<cl::Device> ds;
    if (platforms[pi].getDevices(CL_DEVICE_TYPE_ALL, &ds) != CL_SUCCESS) break;
    for (size_t di = 0; di < ds.size(); ++di)
      if (ds[di]() == device) info_.platform_index = int(pi), info_.device_index = int(di);
  }
  cl_int err = CL_SUCCESS;
  if (!queue) {
    queue_ = cl::CommandQueue(context_, device_, CL_QUEUE_PROFILING_ENABLE, &err);
    cl_check(err, "clCreateCommandQueue");
    return;
  }
  queue_ = cl::CommandQueue(queue, true);
  cl_command_queue_properties props = 0;
  cl_check(queue_.getInfo(CL_QUEUE_PROPERTIES, &props), "clGetCommandQueueInfo(CL_QUEUE_PROPERTIES)");
  if (props & CL_QUEUE_OUT_OF_ORDER_EXEC_MODE_ENABLE)
    throw Error("the OpenCL command queue handed to strata is out-of-order; strata needs an in-order queue");
  cl_device_id qdev = nullptr;
  cl_check(clGetCommandQueueInfo(queue, CL_QUEUE_DEVICE, sizeof qdev, &qdev, nullptr), "clGetCommandQueueInfo");
  if (qdev != device) throw Error("the OpenCL command queue handed to strata belongs to another device");
  profiling_ = (props & CL_QUEUE_PROFILING_ENABLE) != 0;
}

std::string kernel_source() {
  std::string source;
  std::set<std::string> seen;
  for (const char* f : kKernelFiles) expand(f, seen, source);
  return source;
}

namespace {

uint64_t fnv1a(std::string_view s) {
  uint64_t h = 1469598103934665603ull;
  for (unsigned char c : s) h = (h ^ c) * 1099511628211ull;
  return h;
}

// Program binaries built in this process, by (device, driver, options, source hash): a second
// Context on the same device loads the binary instead of compiling again.
struct BinaryCache {
  std::mutex mutex;
  std::map<std::string, std::vector<unsigned char>> binaries;
  uint64_t compiled = 0;
};
BinaryCache& binary_cache() {
  static BinaryCache c;
  return c;
}

[[noreturn]] void throw_build_error(cl_int err, const cl::Program& p, const cl::Device& d, const std::string& options,
                                    const std::string& device_name) {
  const std::string log = build_log(p, d);
  std::ostringstream s;
  s << "clBuildProgram failed: " << cl_error_name(err) << " (" << err << ") with options '" << options << "' on "
    << device_name << "; build log:\n"
    << log;
  throw Error(s.str(), ErrorKind::Device);
}

}  // namespace

std::string build_log(const cl::Program& p, const cl::Device& d) {
  std::string log;
  p.getBuildInfo(d, CL_PROGRAM_BUILD_LOG, &log);
  while (!log.empty() && (log.back() == '\0' || log.back() == '\n')) log.pop_back();
  return log;
}

cl::Program build_program(cl::Context& context, cl::Device& device, const std::string& source,
                          const std::string& options, const std::string& device_name) {
  std::string key = device_name + "|" + device.getInfo<CL_DRIVER_VERSION>() + "|" + options + "|" +
                    std::to_string(fnv1a(source));
  BinaryCache& cache = binary_cache();
  std::lock_guard<std::mutex> lock(cache.mutex);
  cl_int err = CL_SUCCESS;
  auto it = cache.binaries.find(key);
  if (it != cache.binaries.end()) {
    cl::Program::Binaries bins{it->second};
    cl::Program p(context, {device}, bins, nullptr, &err);
    cl_check(err, "clCreateProgramWithBinary");
    err = p.build({device}, options.c_str());
    if (err != CL_SUCCESS) throw_build_error(err, p, device, options, device_name);
    return p;
  }
  cl::Program p(context, source, false, &err);
  cl_check(err, "clCreateProgramWithSource");
  err = p.build({device}, options.c_str());
  if (err != CL_SUCCESS) throw_build_error(err, p, device, options, device_name);
  ++cache.compiled;
  cl::Program::Binaries bins;
  if (p.getInfo(CL_PROGRAM_BINARIES, &bins) == CL_SUCCESS && bins.size() == 1 && !bins[0].empty())
    cache.binaries.emplace(key, std::move(bins[0]));
  return p;
}

uint64_t programs_compiled_from_source() {
  std::lock_guard<std::mutex> lock(binary_cache().mutex);
  return binary_cache().compiled;
}

void Runtime::build_program() {
  auto t0 = std::chrono::steady_clock::now();
  // Quiet unless asked (STRATA_KERNEL_BUILD_LOG=1): the only warnings the kernels
  // give are clang's notes that 16-wide vector arguments change the ABI without AVX-512, which
  // do not apply to functions that are all inlined (Runtime.KernelBuildWarnsOfNothingElse checks).
  const char* show = std::getenv("STRATA_KERNEL_BUILD_LOG");
  const bool show_log = show && *show && std::string(show) != "0";
  const std::string options =
      std::string(kBuildOptions) + " -DST_ROW_W=" + std::to_string(info_.row_width) +
                              " -DST_HOLD=" + std::to_string(info_.held_back) + (tint_ ? " -DST_TINT=1" : "") +
                              (show_log ? "" : " -w");
  program_[tint_] = detail::build_program(context_, device_, kernel_source(), options, info_.name);
  if (show_log) {
    const std::string log = build_log(program_[tint_], device_);
    std::fprintf(stderr, "strata: kernel program build log on %s (options '%s'):\n%s\n", info_.name.c_str(),
                 options.c_str(), log.empty() ? "(empty)" : log.c_str());
  }
  build_ms_ = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
  built_[tint_] = true;
  ++program_builds_;
}

void Runtime::write(cl::Buffer& buffer, size_t offset, size_t bytes, const void* data, const char* what) {
  if (!bytes) return;
  cl_check(queue_.enqueueWriteBuffer(buffer, CL_TRUE, offset, bytes, data),
           (std::string("clEnqueueWriteBuffer(") + what + ")").c_str());
  uploaded_bytes_ += bytes;
}

cl::Kernel Runtime::kernel(const std::string& name) {
  if (!built_[tint_]) build_program();
  auto it = kernels_[tint_].find(name);
  if (it != kernels_[tint_].end()) return it->second;
  cl_int err = CL_SUCCESS;
  cl::Kernel k(program_[tint_], name.c_str(), &err);
  cl_check(err, ("clCreateKernel(" + name + ")").c_str());
  kernels_[tint_].emplace(name, k);
  return k;
}

void Runtime::launch(const std::string& stage, cl::Kernel& k, size_t global, size_t local) {
  if (global == 0) return;
  if (local) global = (global + local - 1) / local * local;
  cl::Event ev;
  cl_int err = queue_.enqueueNDRangeKernel(k, cl::NullRange, cl::NDRange(global),
                                           local ? cl::NDRange(local) : cl::NullRange, nullptr, &ev);
  cl_check(err, ("clEnqueueNDRangeKernel(" + stage + ")").c_str());
  auto it = std::find_if(stages_.begin(), stages_.end(), [&](const StageClock& s) { return s.name == stage; });
  if (it == stages_.end()) {
    stages_.push_back({stage, {}});
    it = stages_.end() - 1;
  }
  it->events.push_back(ev);
}

std::vector<StageTiming> Runtime::take_stage_times() {
  std::vector<StageClock> stages;
  stages.swap(stages_);  // even if the wait below fails, the next frame starts with no events
  cl_check(queue_.finish(), "clFinish");
  std::vector<StageTiming> out;
  for (auto& s : stages) {
    StageTiming t{s.name, 0.0, int(s.events.size())};
    if (!profiling_) {  // a host queue without profiling: launches are counted, not timed
      out.push_back(t);
      continue;
    }
    for (auto& ev : s.events) {
      cl_ulong a = 0, b = 0;
      cl_check(ev.getProfilingInfo(CL_PROFILING_COMMAND_START, &a), "clGetEventProfilingInfo");
      cl_check(ev.getProfilingInfo(CL_PROFILING_COMMAND_END, &b), "clGetEventProfilingInfo");
      t.ms += double(b - a) * 1e-6;
    }
    out.push_back(t);
  }
  return out;
}

cl::Buffer Runtime::allocate(size_t bytes, const char* what) {
  cl_int err = CL_SUCCESS;
  cl::Buffer b(context_, CL_MEM_READ_WRITE, bytes, nullptr, &err);
  cl_check(err, ("clCreateBuffer(" + std::string(what) + ", " + std::to_string(bytes) + " bytes)").c_str());
  device_bytes_ += bytes;
  peak_device_bytes_ = std::max(peak_device_bytes_, device_bytes_);
  return b;
}

}  // namespace strata::detail

namespace strata {
std::vector<DeviceInfo> list_devices() {
  std::vector<DeviceInfo> out;
  for (auto& f : detail::all_devices()) out.push_back(f.info);
  return out;
}
}  // namespace strata
