// strata — rendering a Scene with a method on an OpenCL device.
//
//   strata::Context ctx;                       // PoCL's CPU device unless STRATA_DEVICE says otherwise
//   strata::Renderer r(ctx, strata::default_scene());
//   strata::Frame f = r.render({.method = strata::Method::opaque});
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
//
// The vocabulary (options, frames, statistics, the method enum) is strata/types.hpp, image files
// strata/image_io.hpp; this header includes both, and strata/scene.hpp.
#pragma once

#include <array>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "strata/image_io.hpp"
#include "strata/scene.hpp"
#include "strata/types.hpp"

namespace strata {

namespace detail {  // the private implementation, held by pointer
class Runtime;
class Pipeline;
class MethodSet;
class RayTracer;
struct ContextAccess;
}  // namespace detail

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

// Median, min and max of repeated timings (the way strata reports every time).
struct TimeSummary {
  double median = 0, min = 0, max = 0;
};
TimeSummary summarize(std::vector<double> samples);

// The camera's view-projection as strata uses it (docs/rasterization.md §1): column-major,
// OpenGL conventions (clip z in [-w, w]), computed in double and rounded to float.
std::array<float, 16> view_projection(const Camera& camera, int width, int height);

// A sample position of RenderOptions::samples: the offset from the pixel centre in 1/16 pixel,
// x to the right, y down (screen space, docs/rasterization.md §3), as Direct3D and Vulkan give
// their standard multisample patterns.
struct SamplePosition {
  int x = 0, y = 0;
};
// The positions of `samples` (1, 2, 4, 8 or 16) in the order the samples are rendered and
// averaged: 1 is the pixel centre, the others the standard patterns (docs/rasterization.md §8).
// Throws BadInput for any other count.
const std::vector<SamplePosition>& sample_positions(int samples);
// `view_projection` (column-major, as RenderOptions::view_projection) offset so that the pixel
// centres sample the image at `position`: a translation in NDC of (−2·x/16/width, 2·y/16/height)
// applied after it (in double, rounded to float). What the renderer uses for each sample, and
// mirrors' reflected views inherit; exact_reference (strata/reference.hpp) renders the same
// matrices.
std::array<float, 16> sample_view_projection(const std::array<float, 16>& view_projection, int width, int height,
                                             SamplePosition position);

// The methods `render` accepts, in the order of Method, with their names (to_string) and one
// line each.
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
  // result; with options.read_back (the default) copies the image to the host. Every option is
  // checked first, before any device work: BadInput names the invalid one (a value out of its
  // range, a method given an option it does not take, an enum value cast out of range), and the
  // Renderer is left as it was. Then OutOfResources when the frame's buffers don't fit the device
  // (the message gives the size), Device for other OpenCL errors.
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

  // The per-pixel fragment lists of one frame (count pass, scan, fill), read back. One sample
  // position: options.samples above 1 is refused (BadInput); give the sample's matrix
  // (sample_view_projection) as options.view_projection instead, as exact_reference does.
  Fragments fragments(const RenderOptions& options);

  // The last frame's image in device memory (strata/opencl.hpp).
  DeviceImage device_image() const;

  double upload_ms() const;  // one-time: the scene's upload

 private:
  std::unique_ptr<detail::Pipeline> pipeline_;
  std::unique_ptr<detail::MethodSet> methods_;  // made on first use, with what each prepared (the BSP tree)
  std::unique_ptr<detail::RayTracer> tracer_;  // built on the first ray-traced frame
  std::vector<Vec3> original_positions_, original_normals_;  // as given, for set_object_transform
  std::vector<Mirror> original_mirrors_;
  uint64_t pending_upload_bytes_ = 0;  // written by the constructor and edits since the last frame
  int image_width_ = 0, image_height_ = 0;  // the last frame's, for device_image()
  std::string dynamic_map_method_;  // the method a dynamic environment's cube map was rendered with
  Frame raytrace(const RenderOptions& options, int width, int height);
  void scene_changed(bool geometry);
};

}  // namespace strata
