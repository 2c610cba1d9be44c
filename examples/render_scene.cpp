// strata example: render a scene with one method, write the image, print the frame's statistics.
//
//   strata-example-render [SCENE.json|-] [METHOD] [OUT.png|OUT.exr]
//
// "-" or no scene renders the built-in demo scene; METHOD defaults to "opaque" (see
// `strata methods`); OUT defaults to example.png. Every failure strata reports is a
// strata::Error with a one-line message, so one catch handles bad files, unknown methods and
// OpenCL errors alike.
#include <strata/error.hpp>
#include <strata/renderer.hpp>
#include <strata/scene.hpp>

#include <cstdio>
#include <string>

int main(int argc, char** argv) {
  const std::string scene_path = argc > 1 ? argv[1] : "-";
  const std::string method = argc > 2 ? argv[2] : "opaque";
  const std::string out = argc > 3 ? argv[3] : "example.png";
  try {
    // A scene is plain data: triangles in world space, materials, camera, lights.
    strata::Scene scene = scene_path == "-" ? strata::default_scene() : strata::load_scene(scene_path);

    // The Context picks the OpenCL device (PoCL's CPU device unless STRATA_DEVICE says otherwise)
    // and builds the kernels once. The Renderer uploads the scene once; frames reuse it.
    strata::Context ctx;
    strata::Renderer renderer(ctx, scene);

    strata::RenderOptions options;
    options.method = strata::parse_method(method);  // "opaque", "dual-peel", ...; width/height 0: the scene's image size
    strata::Frame frame = renderer.render(options);

    // frame.image is linear, premultiplied RGBA; write_image converts for 8-bit formats.
    strata::write_image(frame.image, out);

    const strata::FrameStats& s = frame.stats;
    std::printf("%s: %s, %dx%d on %s\n", scene.source.c_str(), s.method.c_str(), s.width, s.height,
                s.device.c_str());
    std::printf("  %u triangles (%u after setup), %llu fragments, depth complexity max %u mean %.2f\n", s.triangles,
                s.setup_triangles, static_cast<unsigned long long>(s.fragments), s.max_depth_complexity,
                s.mean_depth_complexity);
    std::printf("  frame %.3f ms in %u pass(es):", s.frame_ms, s.passes);
    for (const auto& stage : s.stages) std::printf(" %s %.3f", stage.name.c_str(), stage.ms);
    std::printf("\n  one-time: program build %.0f ms, scene upload %.1f ms; read-back %.2f ms\n",
                ctx.program_build_ms(), renderer.upload_ms(), s.readback_ms);
    std::printf("  wrote %s\n", out.c_str());
    return 0;
  } catch (const strata::Error& e) {
    std::fprintf(stderr, "strata-example-render: %s\n", e.what());
    return 1;
  }
}
