// Renders the built-in demo scene at 64x48 with the opaque method through an installed strata
// and checks that the image has the requested size and is not empty. Exit code 0 on success.
#include <strata/error.hpp>
#include <strata/renderer.hpp>
#include <strata/scene.hpp>

#include <cstdio>

int main() {
  try {
    strata::Context ctx;
    strata::Renderer renderer(ctx, strata::default_scene());
    strata::RenderOptions options;
    options.method = "opaque";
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
    return 0;
  } catch (const strata::Error& e) {
    std::fprintf(stderr, "consumer: %s\n", e.what());
    return 1;
  }
}
