// The OpenCL runtime: error messages, device selection, the program cache, build failures, and
// kernel files that compile on their own.
#include <gtest/gtest.h>

#include <sstream>

#include <cstdlib>

#include "context_access.hpp"
#include "runtime.hpp"
#include "test_support.hpp"

namespace strata {
namespace {

using test::error_message;

TEST(Runtime, ErrorsNameTheCallAndTheError) {
  EXPECT_EQ(error_message([] { detail::cl_check(CL_INVALID_VALUE, "clEnqueueFoo(image)"); }),
            "clEnqueueFoo(image) failed: CL_INVALID_VALUE (-30)");
  EXPECT_EQ(error_message([] { detail::cl_check(CL_OUT_OF_RESOURCES, "clFinish"); }),
            "clFinish failed: CL_OUT_OF_RESOURCES (-5)");
  EXPECT_NO_THROW(detail::cl_check(CL_SUCCESS, "clFinish"));
}

TEST(Runtime, DefaultDeviceIsPoclCpu) {
  const DeviceInfo& d = test::context().device();
  EXPECT_EQ(d.platform, "Portable Computing Language");
  EXPECT_EQ(d.type, "cpu");
  EXPECT_NE(d.driver.find("3."), std::string::npos) << d.driver;
}

TEST(Runtime, DeviceSelection) {
  EXPECT_EQ(Context("0:0").device().name, test::context().device().name);
  EXPECT_EQ(Context("pthread").device().name, test::context().device().name);  // name substring
  EXPECT_NE(error_message([] { Context c("7:3"); }).find("no OpenCL device 7:3"), std::string::npos);
  EXPECT_NE(error_message([] { Context c("no-such-device-xyz"); }).find("no OpenCL device matches 'no-such-device-xyz'"),
            std::string::npos);
  ::setenv("STRATA_DEVICE", "no-such-device-xyz", 1);
  std::string env_error = error_message([] { Context c; });
  ::unsetenv("STRATA_DEVICE");
  EXPECT_NE(env_error.find("no-such-device-xyz"), std::string::npos) << "STRATA_DEVICE must be honoured";
  ASSERT_FALSE(list_devices().empty());
}

TEST(Runtime, ProgramIsCompiledOncePerProcess) {
  Scene s = default_scene();
  Renderer a(test::context(), s);
  Frame fa = a.render({.method = Method::opaque, .width = 64, .height = 48});
  uint64_t compiled = detail::programs_compiled_from_source();
  EXPECT_GE(compiled, 1u);
  Context other;  // a second context on the same device loads the binary
  Renderer b(other, s);
  Frame fb = b.render({.method = Method::opaque, .width = 64, .height = 48});
  EXPECT_EQ(detail::programs_compiled_from_source(), compiled);
  EXPECT_EQ(fa.image.rgba, fb.image.rgba);
}

TEST(Runtime, BuildFailureReportsOptionsAndLog) {
  detail::Runtime& rt = detail::runtime_of(test::context());
  const std::string broken = "__kernel void k(__global float* x) { x[0] = undefined_symbol_q; }\n";
  std::string msg = error_message([&] {
    detail::build_program(rt.context(), rt.device(), broken, "-cl-std=CL1.2 -DSTRATA_PROBE=1", rt.info().name);
  });
  EXPECT_NE(msg.find("clBuildProgram failed: CL_BUILD_PROGRAM_FAILURE (-11)"), std::string::npos) << msg;
  EXPECT_NE(msg.find("-cl-std=CL1.2 -DSTRATA_PROBE=1"), std::string::npos) << msg;
  EXPECT_NE(msg.find("undefined_symbol_q"), std::string::npos) << "the build log names the problem: " << msg;
}

// Each kernel file is plain OpenCL C that builds by itself with -I include -I kernels.
TEST(Runtime, KernelFilesBuildOnTheirOwn) {
  detail::Runtime& rt = detail::runtime_of(test::context());
  const std::string opts = "-cl-std=CL1.2 -I " STRATA_SOURCE_DIR "/include -I " STRATA_SOURCE_DIR "/kernels";
  for (const char* f : {"scan.cl", "setup.cl", "binning.cl", "tile.cl", "blend.cl", "layer.cl", "fragments.cl",
                        "abuffer.cl", "bsp.cl", "dual_peel.cl", "kbuffer.cl", "mboit.cl", "peel.cl", "stipple.cl", "wboit.cl",
                        "planar_reflection.cl", "envmap.cl"}) {
    std::string src(detail::embedded_kernel(f));
    ASSERT_FALSE(src.empty()) << f;
    EXPECT_NO_THROW(detail::build_program(rt.context(), rt.device(), src, opts, rt.info().name)) << f;
  }
}

// The library builds its program with -w (quiet); built with warnings on, the kernels may warn of
// one thing only: clang's note that a 16-wide vector argument changes the ABI without AVX-512
// (-Wpsabi, which PoCL does not let a build option turn off), moot as every function is inlined.
// Any other warning is a defect in the kernels.
TEST(Runtime, KernelBuildWarnsOfNothingElse) {
  detail::Runtime& rt = detail::runtime_of(test::context());
  for (int variant = 0; variant < 4; ++variant) {  // both widths, plain and the tint variant (ST_TINT)
    const int width = variant % 2 ? 16 : 8;
    const std::string opts =
        "-cl-std=CL1.2 -DST_ROW_W=" + std::to_string(width) + (variant >= 2 ? " -DST_TINT=1" : "");
    cl::Program p = detail::build_program(rt.context(), rt.device(), detail::kernel_source(), opts, rt.info().name);
    std::istringstream log(detail::build_log(p, rt.device()));
    int abi_notes = 0;
    for (std::string line; std::getline(log, line);) {
      if (line.find("warning:") == std::string::npos) continue;
      if (line.find("without 'avx512f' enabled changes the ABI") != std::string::npos) {
        ++abi_notes;
        continue;
      }
      ADD_FAILURE() << "row width " << width << (variant >= 2 ? " (tint)" : "") << ": " << line;
    }
    RecordProperty("abi_notes_w" + std::to_string(width) + (variant >= 2 ? "_tint" : ""), abi_notes);
  }
}

TEST(Runtime, StageTimesAreNamedAndPositive) {
  Scene s = default_scene();
  Renderer r(test::context(), s);
  Frame f = r.render({.method = Method::opaque, .width = 128, .height = 96});
  std::vector<std::string> names;
  for (const auto& st : f.stats.stages) {
    names.push_back(st.name);
    EXPECT_GE(st.ms, 0.0) << st.name;
    EXPECT_GE(st.launches, 1) << st.name;
  }
  for (const char* want : {"setup.count", "setup.emit", "bin.count", "bin.fill", "raster.layer"})
    EXPECT_NE(std::find(names.begin(), names.end(), want), names.end()) << want;
  EXPECT_GT(f.stats.frame_ms, 0.0);
  EXPECT_GT(f.stats.device_bytes, 0u);
}

// Setup writes the records' barycentric planes (9 floats a record) only for a frame that reads
// them: a Phong or textured material, or the BSP method. The same triangles, unlit and then lit,
// each on a Context of its own (device_bytes is the Context's peak): the lit frame holds exactly
// the planes more, the unlit one a 16-byte stand-in. (That the frames which read planes get them
// is what the shading, texture and BSP tests check: without them those images go wrong.)
TEST(Runtime, RecordsCarryTheirPlanesOnlyForAFrameThatReadsThem) {
  const Scene unlit = test::transparent_triangles(5, 40, 0);
  Scene lit = unlit;
  for (Material& m : lit.materials) m.model = ShadingModel::Phong;
  auto frame = [](const Scene& s) {
    Context ctx;
    Renderer r(ctx, s);
    RenderOptions o;
    o.method = Method::abuffer;
    return r.render(o).stats;
  };
  const FrameStats u = frame(unlit), l = frame(lit);
  ASSERT_GT(u.setup_triangles, 20u);
  EXPECT_EQ(l.setup_triangles, u.setup_triangles);
  EXPECT_EQ(l.device_bytes - u.device_bytes, uint64_t(u.setup_triangles) * 9 * sizeof(float) - 16);
}

}  // namespace
}  // namespace strata
