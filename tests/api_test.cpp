// The library API as host code uses it: one-time work kept across frames, scene edits between
// frames, errors with their kind, and living inside a host's own OpenCL context.
#include <gtest/gtest.h>

#include <CL/cl.h>

#include <cmath>
#include <cstring>

#include "context_access.hpp"
#include "runtime.hpp"
#include "strata/opencl.hpp"
#include "test_support.hpp"

namespace strata {
namespace {

Camera orbit(const Camera& base, double angle) {
  Camera c = base;
  double dx = base.eye.x - base.target.x, dz = base.eye.z - base.target.z;
  c.eye.x = base.target.x + float(dx * std::cos(angle) - dz * std::sin(angle));
  c.eye.z = base.target.z + float(dx * std::sin(angle) + dz * std::cos(angle));
  return c;
}

RenderOptions small(const std::string& method) { return test::sized(method, 160, 120); }

using test::same_bits;

std::array<float, 16> translation(float x, float y, float z) {
  return {1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, x, y, z, 1};
}

TEST(Api, OrbitReusesOneTimeWork) {
  Context ctx;  // its own, so that its first frame builds (or loads) the program
  Scene scene = default_scene();
  Renderer r(ctx, scene);
  for (int i = 0; i < 4; ++i) {
    r.set_camera(orbit(scene.camera, 0.2 * i));
    for (const char* method : {"abuffer", "bsp"}) {
      Frame f = r.render(small(method));
      bool first = i == 0 && std::string(method) == "abuffer";
      EXPECT_EQ(f.stats.program_builds, first ? 1u : 0u) << "frame " << i << " " << method;
      if (first) {
        EXPECT_GT(f.stats.scene_upload_bytes, 0u);  // the Renderer's initial upload
        EXPECT_GT(f.stats.key_rank_ms, 0.0);        // and its ranking of the triangles
      } else if (!f.stats.bsp_built) {              // (the frame that builds the bsp tree uploads its pieces)
        EXPECT_EQ(f.stats.scene_upload_bytes, 0u) << "frame " << i << " " << method;
      }
      if (!first) {
        EXPECT_EQ(f.stats.key_rank_ms, 0.0) << "frame " << i << " " << method;
      }
      EXPECT_EQ(f.stats.bsp_built, i == 0 && std::string(method) == "bsp") << "frame " << i;
    }
  }
}

TEST(Api, EditsEqualAFreshRendererOfTheEditedScene) {
  Scene scene = default_scene();
  ASSERT_GE(scene.objects.size(), 2u);
  ASSERT_GE(scene.lights.size(), 1u);
  Renderer r(test::context(), scene);
  for (const char* method : {"abuffer", "bsp"}) {
    Frame before = r.render(small(method));

    r.set_object_transform(1, translation(0.4f, 0.1f, -0.3f));
    Material m = r.scene().materials[0];
    m.color = {0.2f, 0.9f, 0.3f};
    m.alpha = 0.35f;
    r.set_material(0, m);
    Light l = r.scene().lights[0];
    l.color = {0.5f, 0.6f, 1.0f};
    r.set_light(0, l);
    Frame edited = r.render(small(method));
    EXPECT_GT(edited.stats.scene_upload_bytes, 0u);
    EXPECT_LT(edited.stats.scene_upload_bytes, 64 * sizeof(Vec3) * scene.triangle_count())
        << "an edit rewrites what it changes, not the whole scene";
    EXPECT_EQ(edited.stats.bsp_built, std::string(method) == "bsp") << "a moved object rebuilds the tree";
    EXPECT_FALSE(same_bits(before.image, edited.image)) << method;

    // The device buffers hold exactly the edited scene: a fresh Renderer of r.scene() agrees.
    Renderer fresh(test::context(), r.scene());
    EXPECT_TRUE(same_bits(edited.image, fresh.render(small(method)).image)) << method;

    // The identity restores the object as first given; the old material and light restore the rest.
    r.set_object_transform(1, translation(0, 0, 0));
    r.set_material(0, scene.materials[0]);
    r.set_light(0, scene.lights[0]);
    EXPECT_TRUE(same_bits(before.image, r.render(small(method)).image)) << method;
  }
}

TEST(Api, EditsAreValidated) {
  Renderer r(test::context(), default_scene());
  auto kind_of = [](auto&& call) {
    try {
      call();
    } catch (const Error& e) {
      return e.kind();
    }
    return ErrorKind::Internal;  // no throw: fails the expectations below
  };
  EXPECT_EQ(kind_of([&] { r.set_object_transform(999, translation(0, 0, 0)); }), ErrorKind::BadInput);
  std::array<float, 16> singular{};
  EXPECT_EQ(kind_of([&] { r.set_object_transform(0, singular); }), ErrorKind::BadInput);
  std::array<float, 16> nan_matrix = translation(NAN, 0, 0);
  EXPECT_EQ(kind_of([&] { r.set_object_transform(0, nan_matrix); }), ErrorKind::BadInput);
  Material m;
  m.alpha = 1.5f;
  EXPECT_EQ(kind_of([&] { r.set_material(0, m); }), ErrorKind::BadInput);
  EXPECT_EQ(kind_of([&] { r.set_material(99, Material{}); }), ErrorKind::BadInput);
  Light l;
  l.direction = {0, 0, 0};
  EXPECT_EQ(kind_of([&] { r.set_light(0, l); }), ErrorKind::BadInput);
  // Nothing was applied: the scene is as loaded.
  EXPECT_EQ(r.scene().materials[0].alpha, default_scene().materials[0].alpha);
}

TEST(Api, ErrorsCarryTheirKindAndLeaveTheRendererUsable) {
  Renderer r(test::context(), default_scene());
  Frame good = r.render(small("abuffer"));
  auto expect_kind = [&](const RenderOptions& o, ErrorKind kind) {
    try {
      r.render(o);
      ADD_FAILURE() << "no error for method " << int(o.method);
    } catch (const Error& e) {
      EXPECT_EQ(e.kind(), kind) << e.what();
    }
    EXPECT_TRUE(same_bits(good.image, r.render(small("abuffer")).image)) << "after: " << int(o.method);
  };
  RenderOptions unknown = small("abuffer");
  unknown.method = Method(99);  // no such enumerator
  expect_kind(unknown, ErrorKind::BadInput);
  RenderOptions negative = small("abuffer");
  negative.width = -4;
  expect_kind(negative, ErrorKind::BadInput);
  RenderOptions budget = small("sorted");
  budget.memory_budget = 64;  // below one tile's fragments: the painter's methods cannot fall back
  expect_kind(budget, ErrorKind::OutOfResources);
  EXPECT_THROW(
      {
        try {
          parse_scene("{\"camera\": ", "broken.json", ".");
        } catch (const Error& e) {
          EXPECT_EQ(e.kind(), ErrorKind::BadInput);
          throw;
        }
      },
      Error);
}

// The option enums' names are the command line's: to_string and parse_* invert each other, and
// methods() lists the methods in the enum's order under those names.
TEST(Api, OptionNamesRoundTrip) {
  const std::vector<MethodInfo>& all = methods();
  ASSERT_EQ(all.size(), size_t(Method::mboit) + 1);
  for (size_t i = 0; i < all.size(); ++i) {
    EXPECT_EQ(all[i].method, Method(i)) << all[i].name;
    EXPECT_EQ(to_string(all[i].method), all[i].name);
    EXPECT_EQ(parse_method(all[i].name), all[i].method);
  }
  EXPECT_EQ(parse_method("dual-peel"), Method::dual_peel);
  EXPECT_EQ(parse_method("mlab"), Method::kbuffer);  // kbuffer is multi-layer alpha blending
  EXPECT_EQ(to_string(Method::peel_classic), "peel-classic");
  for (StipplePattern p : {StipplePattern::checker, StipplePattern::bayer4, StipplePattern::bayer8, StipplePattern::random})
    EXPECT_EQ(parse_stipple_pattern(to_string(p)), p);
  for (ReflectionMode m : {ReflectionMode::raster, ReflectionMode::raytrace}) EXPECT_EQ(parse_reflection_mode(to_string(m)), m);
  for (EnvmapKind k : {EnvmapKind::as_loaded, EnvmapKind::latlong, EnvmapKind::cube, EnvmapKind::sphere})
    EXPECT_EQ(parse_envmap_kind(to_string(k)), k);
  EXPECT_EQ(parse_envmap_kind(""), EnvmapKind::as_loaded);
  EXPECT_EQ(to_string(StipplePattern::bayer8), "bayer8");
  EXPECT_EQ(to_string(ReflectionMode::raytrace), "raytrace");
  EXPECT_EQ(to_string(EnvmapKind::cube), "cube");

  auto message = [](auto parse) -> std::string {
    try {
      parse();
    } catch (const Error& e) {
      EXPECT_EQ(e.kind(), ErrorKind::BadInput) << e.what();
      return e.what();
    }
    ADD_FAILURE() << "no error";
    return "";
  };
  std::string m = message([] { parse_method("dual_peel"); });
  EXPECT_NE(m.find("unknown method 'dual_peel'"), std::string::npos) << m;
  for (const MethodInfo& info : all) EXPECT_NE(m.find(info.name), std::string::npos) << info.name << " missing: " << m;
  m = message([] { parse_stipple_pattern("plaid"); });
  EXPECT_NE(m.find("'plaid'"), std::string::npos) << m;
  EXPECT_NE(m.find("checker, bayer4, bayer8, random"), std::string::npos) << m;
  m = message([] { parse_reflection_mode("path"); });
  EXPECT_NE(m.find("raster, raytrace"), std::string::npos) << m;
  m = message([] { parse_envmap_kind("octahedral"); });
  EXPECT_NE(m.find("latlong, cube, sphere"), std::string::npos) << m;
}

// render() checks every option before any device work: a refused frame builds no program,
// uploads nothing (no bsp tree, no environment map) and names the option in library terms, not
// as a command-line flag.
TEST(Api, OptionsAreCheckedBeforeAnyDeviceWork) {
  Context ctx;  // its own: no frame has built the program yet
  Renderer r(ctx, default_scene());
  detail::Runtime& rt = detail::runtime_of(ctx);
  const uint64_t uploaded = rt.uploaded_bytes(), builds = rt.program_builds();
  auto refused = [&](RenderOptions o, const std::string& names) {
    SCOPED_TRACE(names);
    try {
      r.render(o);
      ADD_FAILURE() << "not refused";
    } catch (const Error& e) {
      std::string what = e.what();
      EXPECT_EQ(e.kind(), ErrorKind::BadInput) << what;
      EXPECT_NE(what.find(names), std::string::npos) << what;
      EXPECT_EQ(what.find("--"), std::string::npos) << "a library error names no command-line flag: " << what;
    }
    EXPECT_EQ(rt.uploaded_bytes(), uploaded);
    EXPECT_EQ(rt.program_builds(), builds);
  };
  refused({.method = Method::peel, .layers = -1}, "RenderOptions::layers");
  refused({.method = Method::wboit, .layers = 2}, "layers: method 'wboit'");
  refused({.method = Method::kbuffer, .layers = 9}, "kbuffer keeps at most 8");
  refused({.method = Method::peel, .tolerance = 1.5f}, "RenderOptions::tolerance");
  refused({.method = Method::bsp, .width = -4}, "negative");  // before the bsp tree is built
  refused({.method = Method::bsp, .layers = 3}, "layers: method 'bsp'");
  refused({.method = Method::stipple, .pattern = StipplePattern(99)}, "RenderOptions::pattern");
  refused({.method = Method(99)}, "RenderOptions::method");
  refused({.reflections = ReflectionMode(99)}, "RenderOptions::reflections");
  refused({.envmap = EnvmapKind::cube}, "the scene has no environment");
  refused({.envmap = EnvmapKind(99)}, "RenderOptions::envmap");
  refused({.envmap_size = -1}, "RenderOptions::envmap_size");
  refused({.reflection_depth = 17}, "RenderOptions::reflection_depth");
  refused({.method = Method::abuffer, .read_nearest_keys = true}, "read_nearest_keys: method 'abuffer'");
  RenderOptions traced;
  traced.reflections = ReflectionMode::raytrace;
  traced.use_view_projection = true;
  refused(traced, "RenderOptions::view_projection");
  traced.use_view_projection = false;
  traced.reflection_depth = 65;
  refused(traced, "RenderOptions::reflection_depth");
}

// The host's own OpenCL objects: PoCL's CPU device, found with the C API as an application would.
struct HostOpenCL {
  cl_context context = nullptr;
  cl_device_id device = nullptr;
  cl_command_queue queue = nullptr;
  HostOpenCL() {
    const DeviceInfo& info = test::context().device();
    cl_uint n = 0;
    clGetPlatformIDs(0, nullptr, &n);
    std::vector<cl_platform_id> platforms(n);
    clGetPlatformIDs(n, platforms.data(), nullptr);
    cl_uint nd = 0;
    clGetDeviceIDs(platforms.at(size_t(info.platform_index)), CL_DEVICE_TYPE_ALL, 0, nullptr, &nd);
    std::vector<cl_device_id> devices(nd);
    clGetDeviceIDs(platforms.at(size_t(info.platform_index)), CL_DEVICE_TYPE_ALL, nd, devices.data(), nullptr);
    device = devices.at(size_t(info.device_index));
    cl_int err = CL_SUCCESS;
    context = clCreateContext(nullptr, 1, &device, nullptr, nullptr, &err);
    EXPECT_EQ(err, CL_SUCCESS);
    queue = clCreateCommandQueue(context, device, 0, &err);  // in order, no profiling
    EXPECT_EQ(err, CL_SUCCESS);
  }
  ~HostOpenCL() {
    clReleaseCommandQueue(queue);
    clReleaseContext(context);
  }
};

TEST(Api, LivesInAHostOpenCLContextAndHandsBackAClMem) {
  HostOpenCL host;
  Scene scene = default_scene();
  Frame expected = Renderer(test::context(), scene).render(small("abuffer"));

  Image from_device;
  {
    Context ctx(OpenCLHandles{host.context, host.device, host.queue});
    EXPECT_EQ(ctx.device().name, test::context().device().name);
    Renderer r(ctx, scene);
    RenderOptions o = small("abuffer");
    o.read_back = false;
    Frame f = r.render(o);
    EXPECT_TRUE(f.image.rgba.empty());
    EXPECT_EQ(f.image.width, 160);
    ASSERT_FALSE(f.stats.stages.empty());
    for (const StageTiming& s : f.stats.stages) {
      EXPECT_GT(s.launches, 0) << s.name;
      EXPECT_EQ(s.ms, 0.0) << s.name << ": the host's queue has no profiling";
    }
    DeviceImage img = r.device_image();
    ASSERT_NE(img.buffer, nullptr);
    EXPECT_EQ(img.row_pitch, size_t(160) * 16);
    from_device.width = img.width;
    from_device.height = img.height;
    from_device.rgba.resize(size_t(img.width) * size_t(img.height) * 4);
    // The host reads it on its own queue (strata finished its work before render returned).
    ASSERT_EQ(clEnqueueReadBuffer(host.queue, img.buffer, CL_TRUE, 0, from_device.rgba.size() * sizeof(float),
                                  from_device.rgba.data(), 0, nullptr, nullptr),
              CL_SUCCESS);
  }
  EXPECT_TRUE(same_bits(expected.image, from_device));
  // strata released what it retained: the host's objects are still alive and usable.
  cl_uint refs = 0;
  ASSERT_EQ(clGetContextInfo(host.context, CL_CONTEXT_REFERENCE_COUNT, sizeof refs, &refs, nullptr), CL_SUCCESS);
  EXPECT_GE(refs, 1u);
  EXPECT_EQ(clFinish(host.queue), CL_SUCCESS);
}

TEST(Api, ANullHostQueueGetsItsOwnProfilingQueue) {
  HostOpenCL host;
  Context ctx(OpenCLHandles{host.context, host.device, nullptr});
  Renderer r(ctx, default_scene());
  Frame f = r.render(small("peel"));
  double total = 0;
  for (const StageTiming& s : f.stats.stages) total += s.ms;
  EXPECT_GT(total, 0.0);
}

TEST(Api, BadHostHandlesAreRefused) {
  HostOpenCL host;
  auto kind_of = [](const OpenCLHandles& h) {
    try {
      Context c(h);
    } catch (const Error& e) {
      return e.kind();
    }
    return ErrorKind::Internal;
  };
  EXPECT_EQ(kind_of(OpenCLHandles{nullptr, host.device, nullptr}), ErrorKind::BadInput);
  EXPECT_EQ(kind_of(OpenCLHandles{host.context, nullptr, nullptr}), ErrorKind::BadInput);
  cl_int err = CL_SUCCESS;
  cl_command_queue ooo =
      clCreateCommandQueue(host.context, host.device, CL_QUEUE_OUT_OF_ORDER_EXEC_MODE_ENABLE, &err);
  if (err == CL_SUCCESS) {
    EXPECT_EQ(kind_of(OpenCLHandles{host.context, host.device, ooo}), ErrorKind::BadInput);
    clReleaseCommandQueue(ooo);
  }
}

TEST(Api, DeviceImageBeforeAnyFrameIsAnError) {
  Renderer r(test::context(), default_scene());
  EXPECT_THROW(r.device_image(), Error);
}

TEST(Api, RaytracedFramesCanStayOnTheDeviceToo) {
  Scene scene = default_scene();
  Renderer r(test::context(), scene);
  RenderOptions o = small("opaque");
  o.reflections = ReflectionMode::raytrace;
  Frame host = r.render(o);
  o.read_back = false;
  Frame dev = r.render(o);
  EXPECT_TRUE(dev.image.rgba.empty());
  DeviceImage img = r.device_image();
  Image back;
  back.width = img.width;
  back.height = img.height;
  back.rgba.resize(size_t(img.width) * size_t(img.height) * 4);
  cl_command_queue q = nullptr;
  {
    // read on a queue of strata's own context
    cl_context c = nullptr;
    ASSERT_EQ(clGetMemObjectInfo(img.buffer, CL_MEM_CONTEXT, sizeof c, &c, nullptr), CL_SUCCESS);
    cl_device_id d = nullptr;
    ASSERT_EQ(clGetContextInfo(c, CL_CONTEXT_DEVICES, sizeof d, &d, nullptr), CL_SUCCESS);
    cl_int err = CL_SUCCESS;
    q = clCreateCommandQueue(c, d, 0, &err);
    ASSERT_EQ(err, CL_SUCCESS);
  }
  ASSERT_EQ(clEnqueueReadBuffer(q, img.buffer, CL_TRUE, 0, back.rgba.size() * sizeof(float), back.rgba.data(), 0,
                                nullptr, nullptr),
            CL_SUCCESS);
  clReleaseCommandQueue(q);
  EXPECT_TRUE(same_bits(host.image, back));
}

}  // namespace
}  // namespace strata
