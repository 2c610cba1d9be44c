// strata — rendering a Scene with a method on an OpenCL device.
//
//   strata::Context ctx;                       // PoCL's CPU device unless STRATA_DEVICE says otherwise
//   strata::Renderer r(ctx, strata::default_scene());
//   strata::Frame f = r.render({.method = "opaque"});
//   strata::write_image(f.image, "out.png");
#pragma once

#include <array>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "strata/scene.hpp"

namespace strata {

namespace detail {
class Runtime;
class Pipeline;
struct BspState;
class RayTracer;
}  // namespace detail

struct DeviceInfo {
  int platform_index = -1;
  int device_index = -1;
  std::string platform;
  std::string name;
  std::string version;  // device OpenCL version
  std::string driver;   // e.g. the PoCL version
  std::string type;     // "cpu", "gpu", "accelerator", "other"
  uint32_t compute_units = 0;
  uint64_t global_memory = 0;
};

// Every OpenCL device of every platform, in platform order.
std::vector<DeviceInfo> list_devices();

// An OpenCL device with its queue and the built program of strata's kernels.
//
// `device_spec` picks the device: "" means the environment variable STRATA_DEVICE if set, else
// PoCL's CPU device (else the first CPU device, else the first device); "P:D" is platform P,
// device D as `strata devices` numbers them; any other text selects the first device whose
// platform or device name contains it (case-insensitive).
class Context {
 public:
  explicit Context(const std::string& device_spec = "");
  ~Context();
  Context(const Context&) = delete;
  Context& operator=(const Context&) = delete;

  const DeviceInfo& device() const;
  double program_build_ms() const;  // one-time: the build of the kernel program
  detail::Runtime& runtime() { return *runtime_; }

 private:
  std::unique_ptr<detail::Runtime> runtime_;
};

struct RenderOptions {
  std::string method = "opaque";
  int width = 0;   // 0: the scene's image size
  int height = 0;
  // peel, peel-classic: at most this many passes (0: until a pass finds no fragment)
  int layers = 0;
  // peel, peel-classic: also stop once every pixel's remaining transmittance is below this
  // (0: off)
  float tolerance = 0.0f;
  // stipple: "checker" (3 levels), "bayer4" (17), "bayer8" (65), "random"
  std::string pattern = "bayer4";
  // abuffer, sorted, convex, bsp: the most device memory the fragment storage may take (0: no
  // limit). Storage is the largest tile's fragments for each tile composited at once (up to 64);
  // a budget lowers that count. If one tile alone exceeds it, abuffer peels until done (the same
  // result, in O(pixels) memory) and the painter's methods fail.
  uint64_t memory_budget = 0;
  // The scene's planar mirrors (with the opaque method): rendered through their reflection
  // matrix into a stencil mask of each mirror's visible pixels; `stencil` false renders the
  // reflection unmasked, the seed's failure case (reflections outside the mirror).
  bool mirrors = true;
  bool stencil = true;
  // "raster": the methods above; "raytrace": the ray-traced reference of the same scene and
  // shading (Embree; mirrors and reflective materials traced exactly, up to `reflection_depth`
  // bounces, every surface opaque).
  std::string reflections = "raster";
  // Scenes with an environment: the parameterization the reflective materials sample ("latlong",
  // "cube", "sphere"; "" as loaded), converted on the device.
  std::string envmap = "";
  int reflection_depth = 4;
  bool read_nearest_keys = false;  // opaque: also return each pixel's nearest key
  // When set, this column-major OpenGL clip matrix (clip z in [-w, w]) replaces the scene
  // camera's view-projection; shading still uses the camera's eye.
  bool use_view_projection = false;
  float view_projection[16] = {};
};

struct StageTiming {
  std::string name;  // the kernel launch's name, e.g. "raster.nearest"
  double ms = 0;     // device time summed over the frame's launches of this stage
  int launches = 0;
};

struct FrameStats {
  std::string method;
  std::string device;
  int width = 0;
  int height = 0;
  uint32_t triangles = 0;        // source triangles
  uint32_t setup_triangles = 0;  // after clipping and rejection
  uint32_t clipped = 0;          // source triangles that needed clipping
  uint32_t culled = 0;           // source triangles entirely outside a clip plane
  uint32_t degenerate = 0;       // zero-area setup triangles
  uint32_t nan = 0;              // source triangles with non-finite coordinates
  uint64_t bin_entries = 0;      // (tile, triangle) pairs
  uint64_t fragments = 0;        // covered pixels summed over all triangles
  uint32_t max_depth_complexity = 0;
  double mean_depth_complexity = 0;  // over pixels with at least one fragment
  uint32_t passes = 0;               // rasterization passes over the scene's triangles
  uint32_t layers = 0;               // layers composited (peeling: passes that found a fragment)
  uint32_t tile_slots = 0;           // fragment-buffer methods: tiles filled and composited at once
  uint64_t fragment_bytes = 0;       // device memory of the fragment storage (slots × largest tile)
  // bsp: the tree (built once per scene, outside the frame time) and its pieces
  double bsp_build_ms = 0;
  uint32_t bsp_nodes = 0;
  uint32_t bsp_splits = 0;
  uint32_t bsp_depth = 0;
  uint32_t bsp_pieces = 0;
  double frame_ms = 0;               // wall time of the frame (camera to image in device memory)
  std::vector<StageTiming> stages;
  double readback_ms = 0;     // copying the image (and keys) to the host, outside frame_ms
  uint64_t device_bytes = 0;  // peak device memory held by strata's buffers (scene included)
};

// Linear RGBA, premultiplied alpha, row 0 at the top.
struct Image {
  int width = 0;
  int height = 0;
  std::vector<float> rgba;
};

struct Frame {
  Image image;
  FrameStats stats;
  std::vector<uint64_t> nearest_key;  // per pixel, ~0 where empty (RenderOptions::read_nearest_keys)
};

// Per-pixel fragments (the rasterizer's output that the transparency methods consume):
// pixel p = y·width + x holds fragments [offset[p], offset[p] + count[p]) in primitive order,
// each with its key (depth bits << 32 | primitive id) and premultiplied RGBA.
struct Fragments {
  int width = 0;
  int height = 0;
  std::vector<uint32_t> count;
  std::vector<uint32_t> offset;
  std::vector<uint64_t> key;
  std::vector<float> rgba;  // 4 per fragment
  FrameStats stats;         // setup counters and coverage of this frame
};

// Median, min and max of repeated timings (the way strata reports every time).
struct TimeSummary {
  double median = 0, min = 0, max = 0;
};
TimeSummary summarize(std::vector<double> samples);

// The camera's view-projection as strata uses it (docs/rasterization.md §1): column-major,
// OpenGL conventions (clip z in [-w, w]), computed in double and rounded to float.
std::array<float, 16> view_projection(const Camera& camera, int width, int height);

struct MethodInfo {
  std::string name;
  std::string summary;
};

// The methods `render` accepts, with one line each.
const std::vector<MethodInfo>& methods();

class Renderer {
 public:
  // Uploads the scene once; frames reuse it.
  Renderer(Context& context, const Scene& scene);
  ~Renderer();
  Renderer(const Renderer&) = delete;
  Renderer& operator=(const Renderer&) = delete;

  // Renders one frame: setup, binning, the method's passes, compositing. Waits for the result.
  Frame render(const RenderOptions& options);

  // Moves the camera for the next frames (a camera path); the scene's geometry stays uploaded
  // and a `bsp` tree stays built.
  void set_camera(const Camera& camera);

  // The per-pixel fragment lists of one frame (count pass, scan, fill), read back.
  Fragments fragments(const RenderOptions& options);

  double upload_ms() const;  // one-time: the scene's upload

 private:
  std::unique_ptr<detail::Pipeline> pipeline_;
  std::unique_ptr<detail::BspState> bsp_;  // built on the first `bsp` frame, then reused
  std::unique_ptr<detail::RayTracer> tracer_;  // built on the first ray-traced frame
  Frame raytrace(const RenderOptions& options, int width, int height);
};

// Writes an image through OpenImageIO: .exr as float linear premultiplied RGBA; .png (and other
// 8-bit formats) as sRGB-encoded straight alpha. Throws strata::Error naming the file.
void write_image(const Image& image, const std::string& path);

// Throws strata::Error naming the file when OpenImageIO cannot write its format (by extension).
void check_image_format(const std::string& path);

// Reads an image through OpenImageIO into linear premultiplied RGBA (sRGB decoded for 8-bit).
Image read_image(const std::string& path);

}  // namespace strata
