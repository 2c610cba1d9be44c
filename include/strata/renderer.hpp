// strata — rendering a Scene with a method on an OpenCL device.
//
//   strata::Context ctx;                       // PoCL's CPU device unless STRATA_DEVICE says otherwise
//   strata::Renderer r(ctx, strata::default_scene());
//   strata::Frame f = r.render({.method = "opaque"});
//   strata::write_image(f.image, "out.png");
//
// Errors: every function here throws strata::Error (strata/error.hpp) and nothing else, with
// ErrorKind::BadInput for invalid arguments, Device for OpenCL failures, OutOfResources when the
// device or host runs out of memory. After an Error the Context and Renderer stay usable.
//
// Threads: a Context and the Renderers made from it form one unit that one thread uses at a
// time (they share a command queue and device buffers); different Contexts may be used from
// different threads at once, even on the same device. Free functions (list_devices, summarize,
// view_projection, methods, write_image, read_image) and the Scene loaders are safe to call from
// any thread. No OpenCL types appear here: strata/opencl.hpp holds the interoperation with an
// OpenCL application (handing strata a cl_context, getting the image as a cl_mem).
#pragma once

#include <array>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "strata/scene.hpp"

namespace strata {

namespace detail {  // the private implementation, held by pointer
class Runtime;
class Pipeline;
struct BspState;
class RayTracer;
struct ContextAccess;
}  // namespace detail

// The largest image side strata renders (width and height each in 1..max_image_side).
inline constexpr int max_image_side = 8192;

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
  uint64_t max_allocation = 0;  // the largest single buffer (CL_DEVICE_MAX_MEM_ALLOC_SIZE)
  uint32_t native_float_width = 0;  // CL_DEVICE_NATIVE_VECTOR_WIDTH_FLOAT
  // The lanes the exact method's kernel composites a tile row in (Context): 16 on devices with
  // 16-wide native float vectors (512-bit units), 8 otherwise; every width gives the same bits.
  int row_width = 0;
};

// Every OpenCL device of every platform, in platform order. Throws ErrorKind::Device when there
// is no OpenCL platform.
std::vector<DeviceInfo> list_devices();

struct OpenCLHandles;  // strata/opencl.hpp
struct DeviceImage;    // strata/opencl.hpp

// An OpenCL device with its queue and the built program of strata's kernels.
//
// `device_spec` picks the device: "" means the environment variable STRATA_DEVICE if set, else
// PoCL's CPU device (else the first CPU device, else the first device); "P:D" is platform P,
// device D as `strata devices` numbers them; any other text selects the first device whose
// platform or device name contains it (case-insensitive).
//
// Costs: finding the device and making its queue (milliseconds). The kernel program is built on
// the first frame (program_build_ms(): about 30 ms from PoCL's cache, seconds cold).
// Throws ErrorKind::BadInput when no device matches `device_spec`, Device when OpenCL fails.
class Context {
 public:
  // `row_width` 8 or 16 forces the kernels' row width (DeviceInfo::row_width); 0 takes the
  // environment variable STRATA_VECTOR_WIDTH if set, else the device's native float width.
  explicit Context(const std::string& device_spec = "", int row_width = 0);
  // Lives inside an OpenCL application's own context, device and (optional) queue; see
  // strata/opencl.hpp.
  explicit Context(const OpenCLHandles& handles);
  ~Context();
  Context(const Context&) = delete;
  Context& operator=(const Context&) = delete;
  // Movable: the device, queue and program move with it, and Renderers made from the source
  // keep working (they hold the device state, not the Context object). Move-assigning releases
  // the target's own device state first, so its Renderers must be gone by then. A moved-from
  // Context may only be destroyed or assigned to.
  Context(Context&&) noexcept;
  Context& operator=(Context&&) noexcept;

  const DeviceInfo& device() const;
  double program_build_ms() const;  // one-time: the build of the kernel program

 private:
  friend struct detail::ContextAccess;  // strata's own code reaches the device state through it
  std::unique_ptr<detail::Runtime> runtime_;
};

struct RenderOptions {
  // One of methods() (docs/methods.md). sorted and convex blend objects in the painter's order
  // (by the distance of each object's centre from the eye): they refuse a scene that has
  // triangles but no objects (BadInput naming the method), and draw triangles that belong to no
  // object behind every object, in an unspecified order among themselves.
  std::string method = "opaque";
  int width = 0;   // 0: the scene's image size
  int height = 0;
  // peel, peel-classic: at most this many passes, one layer each (0: until a pass finds no
  // fragment). dual-peel: at most this many layers, peeled two a pass in ⌈layers/2⌉ passes (0:
  // until a pass finds none). kbuffer: K, the fragments kept per pixel (0: the default, 4; at
  // most 8). Negative values, and a nonzero value for any other method, are refused (BadInput).
  int layers = 0;
  // peel, peel-classic: also stop once every pixel's remaining transmittance is below this.
  // Scenes with mirrors, every method: render no reflection whose weight (the product of the
  // reflectivities on its path) is below this. 0: off.
  float tolerance = 0.0f;
  // stipple: "checker" (3 levels), "bayer4" (17), "bayer8" (65), "random"
  std::string pattern = "bayer4";
  // abuffer, sorted, convex, bsp: the most device memory the fragment storage may take (0: no
  // limit). Storage is the largest tile's fragments for each tile composited at once (up to 64);
  // a budget lowers that count. abuffer stores fragments only for tiles of more than 256
  // triangles (none otherwise); if one such tile alone exceeds the budget, abuffer peels until
  // done (the same result, in O(pixels) memory). The painter's methods fail.
  uint64_t memory_budget = 0;
  // The scene's planar mirrors, under every method: each mirror's reflection is rendered with
  // the frame's own method through the mirror's reflection matrix, over the tiles the mirror
  // covers, and its fragments take k·reflection + (1 − k)·their own colour, composited with
  // their own alpha like any other fragment (docs/reflections.md); mirrors seen in mirrors too,
  // up to `reflection_depth` levels. false renders mirrors as plain surfaces. `stencil` false
  // (the opaque method only, one bounce) renders each reflection unmasked instead, to show
  // what the mask is for (the reflection then also appears outside the mirror).
  bool mirrors = true;
  bool stencil = true;
  // "raster": the methods above; "raytrace": the ray-traced reference of the same scene and
  // shading (Embree; every hit along a ray composited front to back in the key's order, mirrors
  // and reflective materials traced exactly, up to `reflection_depth` bounces).
  std::string reflections = "raster";
  // Scenes with an environment: the parameterization the reflective materials sample ("latlong",
  // "cube", "sphere"; "" as loaded), converted on the device.
  std::string envmap = "";
  // The width of the map the reflective materials sample: a cube map's face size, a lat-long's
  // width (its height is half), a sphere map's side; the map is resampled to it on the device
  // once per value (0: as loaded, or for a conversion a cube face a quarter of a lat-long's
  // width). The ray-traced reference always samples the map as loaded.
  int envmap_size = 0;
  // Scenes whose environment has a box: look the map up box-projected (parallax-corrected, from
  // the capture point towards where the reflected ray leaves the box); false looks it up by the
  // reflection direction alone, as if the environment were infinitely far. The ray tracer always
  // honours the box.
  bool envmap_box = true;
  // Reflections per path, in the raster (mirror levels: a mirror seen in a mirror is level 2) and
  // the ray tracer alike; 0 renders mirrors as plain surfaces. At most 16 in the raster, 64 in
  // the ray tracer.
  int reflection_depth = 4;
  bool read_nearest_keys = false;  // opaque: also return each pixel's nearest key
  // When set, this column-major OpenGL clip matrix (clip z in [-w, w]) replaces the scene
  // camera's view-projection; shading still uses the camera's eye.
  bool use_view_projection = false;
  float view_projection[16] = {};
  // false leaves the image in device memory only (Frame::image gets its size and no texels;
  // Renderer::device_image() in strata/opencl.hpp hands it out as a cl_mem).
  bool read_back = true;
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
  uint32_t nan = 0;              // source triangles with non-finite coordinates (dropped; validate
                                 // accepts such vertices, scene.hpp)
  uint64_t bin_entries = 0;      // (tile, triangle) pairs
  uint64_t fragments = 0;        // covered pixels summed over all triangles
  uint32_t max_depth_complexity = 0;
  double mean_depth_complexity = 0;  // over pixels with at least one fragment
  uint32_t passes = 0;               // rasterization passes over the scene's triangles
  uint32_t layers = 0;               // layers composited (peeling: passes that found a fragment)
  uint32_t reflection_passes = 0;    // mirror views rendered (their passes are in `passes`)
  uint32_t reflection_levels = 0;    // the deepest mirror level rendered (0: none)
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
  // One-time work this frame did (all zero/false at steady state): kernel program builds during
  // the call; scene data written to the device since this Renderer's previous frame (the first
  // frame counts the Renderer's initial upload, later ones what scene edits rewrote); the host
  // time spent ranking the triangles for their key ids since then (the first frame counts the
  // Renderer's ranking, later ones the re-rankings of set_object_transform and set_material,
  // O(n log n) each); the bsp tree built; a dynamic environment's cube map rendered.
  uint32_t program_builds = 0;
  uint64_t scene_upload_bytes = 0;
  double key_rank_ms = 0;
  bool bsp_built = false;
  bool environment_rendered = false;
};

// Linear RGBA, premultiplied alpha, row 0 at the top.
struct Image {
  int width = 0;
  int height = 0;
  std::vector<float> rgba;
};

// A depth key is (depth bits << 32 | key id): the key id is the triangle's canonical rank
// (strata::key_ids, scene.hpp), not its index in Scene's list, so that no exact method depends on
// the list's order. primitive_of_key[id] is the triangle's index (into Scene::positions,
// normals, triangle_material, objects) as the scene was when the frame was rendered: edits that
// move geometry or change materials rank the triangles again.
struct Frame {
  Image image;
  FrameStats stats;
  std::vector<uint64_t> nearest_key;  // per pixel, ~0 where empty (RenderOptions::read_nearest_keys)
  std::vector<uint32_t> primitive_of_key;  // key id → triangle index (with read_nearest_keys)
};

// Per-pixel fragments (the rasterizer's output that the transparency methods consume):
// pixel p = y·width + x holds fragments [offset[p], offset[p] + count[p]) in key-id order, each
// with its key (depth bits << 32 | key id) and premultiplied RGBA; the triangle that made
// fragment i is primitive_of_key[uint32_t(key[i])].
struct Fragments {
  int width = 0;
  int height = 0;
  std::vector<uint32_t> count;
  std::vector<uint32_t> offset;
  std::vector<uint64_t> key;
  std::vector<float> rgba;  // 4 per fragment
  std::vector<uint32_t> primitive_of_key;  // key id → triangle index (empty from read_deep_exr)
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

// A scene uploaded to a Context's device, and the frames rendered from it.
//
// One-time work is kept across frames and redone only when an edit needs it:
//   the kernel program        per Context (never again)
//   the scene's buffers       uploaded by the constructor; edits rewrite only what they change
//   the triangles' key ids    ranked by the constructor (strata::key_ids); again after
//                             set_object_transform and set_material
//   a `bsp` tree              built on the first bsp frame; rebuilt after set_object_transform
//   a dynamic environment     rendered on the first frame with its method (again for another
//                             method), and again after any edit of the scene
//   the ray tracer's BVH      built on the first raytrace frame; again after any edit
//   converted environment maps per parameterization, once
class Renderer {
 public:
  // Copies the scene and uploads it (upload_ms()); the caller's Scene may go away afterwards.
  // Costs O(triangles) host work, the key ids' O(n log n) ranking (0.2 ms for 4000 triangles,
  // 0.1 s for 10^6), and one transfer. First, before any device work, runs strata::validate
  // (scene.hpp), the loader's validation: throws BadInput naming the field for any index, count,
  // camera or number it refuses (a scene built in code is checked as a loaded one is);
  // Device/OutOfResources when the upload fails.
  Renderer(Context& context, const Scene& scene);
  ~Renderer();
  Renderer(const Renderer&) = delete;
  Renderer& operator=(const Renderer&) = delete;
  // Movable: the uploaded scene, built trees and the last frame's image move with it, nothing
  // is copied or re-uploaded. A moved-from Renderer may only be destroyed or assigned to.
  Renderer(Renderer&&) noexcept;
  Renderer& operator=(Renderer&&) noexcept;

  // Renders one frame: setup, binning, the method's passes, compositing, and waits for the
  // result; with options.read_back (the default) copies the image to the host. Throws BadInput
  // for unknown methods and invalid options (naming them), OutOfResources when the frame's
  // buffers don't fit the device (the message gives the size), Device for other OpenCL errors.
  Frame render(const RenderOptions& options);

  // Scene edits for the next frames; each is O(what it changes), plus for set_object_transform
  // and set_material the key ids' O(n log n) ranking on the host (a fresh Renderer of the edited
  // scene must give the same bits, and the ids are a function of positions, normals and
  // materials; only the span of ids that changed is rewritten), and throws BadInput for an index
  // out of range or an invalid value.
  //
  // Every edit is checked by the same pieces as validate() before anything changes, and names
  // the field ("set_camera: camera.fov_y_deg must be in (0, 180), got 0"); a refused edit leaves
  // the Renderer as it was.
  //
  // set_camera: moves the camera (a camera path); nothing is re-uploaded or rebuilt. Checked as
  // validate() checks a scene's camera (eye != target, up not parallel to the view, fov_y_deg in
  // (0, 180), 0 < near < far, every number finite).
  void set_camera(const Camera& camera);
  // set_object_transform: places object `object` by the column-major 4×4 affine matrix
  // `column_major`, applied to the object's vertices as the scene first gave them (not
  // cumulative; the identity restores them). Normals follow by the inverse transpose. Mirrors
  // whose reflector is this object move with it. Rewrites the object's vertices on the device.
  // Refuses a non-finite, non-affine or singular matrix, one that takes a finite vertex, normal or
  // mirror plane beyond the float range, and one that moves a dynamic environment's capture
  // point (its object's centre, without Environment::capture) out of the environment's box.
  void set_object_transform(uint32_t object, const std::array<float, 16>& column_major);
  // set_material / set_light: replace material `index` / light `index` (checked as validate()
  // checks materials[i] / lights[i]). Rewrites one entry on the device.
  void set_material(uint32_t index, const Material& material);
  void set_light(uint32_t index, const Light& light);

  // The scene as the frames see it (edits applied).
  const Scene& scene() const;

  // The per-pixel fragment lists of one frame (count pass, scan, fill), read back.
  Fragments fragments(const RenderOptions& options);

  // The last frame's image in device memory (strata/opencl.hpp).
  DeviceImage device_image() const;

  double upload_ms() const;  // one-time: the scene's upload

 private:
  std::unique_ptr<detail::Pipeline> pipeline_;
  std::unique_ptr<detail::BspState> bsp_;  // built on the first `bsp` frame, then reused
  std::unique_ptr<detail::RayTracer> tracer_;  // built on the first ray-traced frame
  std::vector<Vec3> original_positions_, original_normals_;  // as given, for set_object_transform
  std::vector<Mirror> original_mirrors_;
  uint64_t pending_upload_bytes_ = 0;  // written by the constructor and edits since the last frame
  int image_width_ = 0, image_height_ = 0;  // the last frame's, for device_image()
  std::string dynamic_map_method_;  // the method a dynamic environment's cube map was rendered with
  Frame raytrace(const RenderOptions& options, int width, int height);
  void scene_changed(bool geometry);
};

// Writes an image through OpenImageIO: .exr as float linear premultiplied RGBA; .png (and other
// 8-bit formats) as sRGB-encoded straight alpha. Throws strata::Error naming the file.
void write_image(const Image& image, const std::string& path);

// Throws strata::Error naming the file when OpenImageIO cannot write its format (by extension).
void check_image_format(const std::string& path);

// Reads an image through OpenImageIO into linear premultiplied RGBA (sRGB decoded for 8-bit).
Image read_image(const std::string& path);

}  // namespace strata
