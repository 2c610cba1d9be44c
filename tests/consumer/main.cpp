// Renders the built-in demo scene at 64x48 with the opaque method through an installed strata
// and checks that the image has the requested size and is not empty; then does the same inside
// an OpenCL context of its own, taking the image back as a cl_mem, and checks that it is the
// same image bit for bit; then on a queue made with clCreateCommandQueueWithProperties in a file
// that includes strata/opencl.hpp first (opencl_target.cpp); then checks that a scene built in
// code and a camera edit are refused like a loaded scene's (BadInput, naming the field), and that
// the installed headers' version is the library's. Exit code 0 on success. Built twice: with
// find_package(strata) and with `pkg-config --cflags --libs strata`. Every public header is
// included, so that each compiles at the standard the package asks for.
#include <strata/deep_image.hpp>
#include <strata/environment.hpp>
#include <strata/error.hpp>
#include <strata/opencl.hpp>
#include <strata/reference.hpp>
#include <strata/reflection.hpp>
#include <strata/renderer.hpp>
#include <strata/scene.hpp>
#include <strata/version.hpp>

#include <cstdio>
#include <cstring>
#include <string>
#include <vector>

#include "opencl_target.hpp"
// CMakeLists.txt asks for C++14; strata::strata's PUBLIC cxx_std_17 must have raised it.
static_assert(__cplusplus >= 201703L, "strata's headers need C++17; the package should have asked for it");

namespace {

// True when `call` throws a strata::Error of kind BadInput whose message contains `field`.
template <typename F>
bool refused(const char* what, const std::string& field, F&& call) {
  try {
    call();
  } catch (const strata::Error& e) {
    if (e.kind() == strata::ErrorKind::BadInput && std::string(e.what()).find(field) != std::string::npos) {
      std::printf("consumer: %s refused: %s\n", what, e.what());
      return true;
    }
    std::fprintf(stderr, "consumer: %s: want BadInput naming %s, got %s: %s\n", what, field.c_str(),
                 strata::to_string(e.kind()), e.what());
    return false;
  }
  std::fprintf(stderr, "consumer: %s was accepted\n", what);
  return false;
}

// The image of `options` rendered inside a context the program made itself, read back through
// the cl_mem strata hands out. Empty on any OpenCL failure (reported).
// The cl_device_id of the device strata chose; null on any OpenCL failure.
cl_device_id find_device(const strata::DeviceInfo& device) {
  cl_uint n = 0;
  if (clGetPlatformIDs(0, nullptr, &n) != CL_SUCCESS || n <= cl_uint(device.platform_index)) return nullptr;
  std::vector<cl_platform_id> platforms(n);
  clGetPlatformIDs(n, platforms.data(), nullptr);
  cl_uint nd = 0;
  cl_platform_id platform = platforms[size_t(device.platform_index)];
  if (clGetDeviceIDs(platform, CL_DEVICE_TYPE_ALL, 0, nullptr, &nd) != CL_SUCCESS) return nullptr;
  std::vector<cl_device_id> devices(nd);
  clGetDeviceIDs(platform, CL_DEVICE_TYPE_ALL, nd, devices.data(), nullptr);
  return devices.at(size_t(device.device_index));
}

std::vector<float> render_in_own_context(const strata::DeviceInfo& device, strata::RenderOptions options) {
  cl_device_id dev = find_device(device);
  if (!dev) return {};
  cl_int err = CL_SUCCESS;
  cl_context context = clCreateContext(nullptr, 1, &dev, nullptr, nullptr, &err);
  cl_command_queue queue = clCreateCommandQueue(context, dev, 0, &err);
  std::vector<float> texels;
  {
    strata::Context ctx(strata::OpenCLHandles{context, dev, queue});
    strata::Renderer renderer(ctx, strata::default_scene());
    options.read_back = false;
    renderer.render(options);
    strata::DeviceImage img = renderer.device_image();
    texels.resize(size_t(img.width) * size_t(img.height) * 4);
    err = clEnqueueReadBuffer(queue, img.buffer, CL_TRUE, 0, texels.size() * sizeof(float), texels.data(), 0, nullptr,
                              nullptr);
    if (err != CL_SUCCESS) {
      std::fprintf(stderr, "consumer: clEnqueueReadBuffer of strata's image failed (%d)\n", err);
      texels.clear();
    }
  }
  clReleaseCommandQueue(queue);
  clReleaseContext(context);
  return texels;
}

}  // namespace

int main() {
  if (std::strcmp(strata::version(), STRATA_VERSION_STRING) != 0) {
    std::fprintf(stderr, "consumer: library version %s, headers %s\n", strata::version(), STRATA_VERSION_STRING);
    return 1;
  }
  std::printf("consumer: strata %s (C++ standard %ld)\n", strata::version(), long(__cplusplus));
  try {
    strata::Context ctx;
    strata::Renderer renderer(ctx, strata::default_scene());
    strata::RenderOptions options;
    options.method = strata::parse_method("opaque");  // the command line's names
    if (strata::to_string(options.method) != "opaque" || strata::parse_method("dual-peel") != strata::Method::dual_peel) {
      std::fprintf(stderr, "consumer: method names do not round-trip\n");
      return 1;
    }
    options.width = 64;
    options.height = 48;
    strata::Frame frame = renderer.render(options);

    const strata::Image& img = frame.image;
    if (img.width != 64 || img.height != 48 || img.rgba.size() != size_t(64) * 48 * 4) {
      std::fprintf(stderr, "consumer: unexpected image %dx%d (%zu floats)\n", img.width, img.height, img.rgba.size());
      return 1;
    }
    size_t covered = 0;
    for (size_t i = 3; i < img.rgba.size(); i += 4)
      if (img.rgba[i] > 0.0f) ++covered;
    if (covered == 0 || frame.stats.fragments == 0) {
      std::fprintf(stderr, "consumer: the image is empty (%llu fragments)\n",
                   static_cast<unsigned long long>(frame.stats.fragments));
      return 1;
    }
    std::printf("consumer: %dx%d on %s, %zu covered pixels, %llu fragments\n", img.width, img.height,
                frame.stats.device.c_str(), covered, static_cast<unsigned long long>(frame.stats.fragments));

    std::vector<float> own = render_in_own_context(ctx.device(), options);
    if (own.size() != img.rgba.size() || std::memcmp(own.data(), img.rgba.data(), own.size() * sizeof(float)) != 0) {
      std::fprintf(stderr, "consumer: the image rendered in the program's own OpenCL context differs\n");
      return 1;
    }
    std::printf("consumer: the same image from the program's own cl_context, as a cl_mem\n");

    if (render_on_queue_with_properties(find_device(ctx.device())) != 0) return 1;
    std::printf("consumer: a queue from clCreateCommandQueueWithProperties, strata/opencl.hpp included first\n");

    // A scene built in code is checked as a loaded one is, before any device work.
    strata::Scene bad = strata::default_scene();
    bad.objects[0].triangle_count = bad.triangle_count() + 1;
    if (!refused("an object past the triangle list", "objects[0].triangle_count",
                 [&] { strata::Renderer r(ctx, bad); }))
      return 1;
    // And so is every edit; a refused edit leaves the Renderer as it was.
    strata::Camera camera = renderer.scene().camera;
    camera.target = camera.eye;
    if (!refused("set_camera with eye == target", "set_camera: camera.target", [&] { renderer.set_camera(camera); }))
      return 1;
    strata::Frame again = renderer.render(options);
    if (again.image.rgba != img.rgba) {
      std::fprintf(stderr, "consumer: the image changed after a refused edit\n");
      return 1;
    }
    return 0;
  } catch (const strata::Error& e) {
    std::fprintf(stderr, "consumer: %s\n", e.what());
    return 1;
  }
}
