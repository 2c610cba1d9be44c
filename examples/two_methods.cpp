// strata example: a scene built in code, rendered with the exact method and an approximation,
// their speed and their difference, then a short camera orbit that reuses the uploaded scene.
//
//   strata-example-two-methods [APPROX_METHOD] [OUT_DIR]
//
// APPROX_METHOD defaults to "wboit" (any of `strata methods`); OUT_DIR (default ".") receives
// exact.png, approx.png and orbit-N.png.
#include <strata/error.hpp>
#include <strata/reference.hpp>
#include <strata/renderer.hpp>
#include <strata/scene.hpp>

#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

namespace {

// Adds an axis-aligned quad (two triangles, counter-clockwise seen along +normal) as one object.
void add_quad(strata::Scene& s, const std::string& name, strata::Vec3 centre, strata::Vec3 u, strata::Vec3 v,
              uint32_t material) {
  auto at = [&](float a, float b) {
    return strata::Vec3{centre.x + a * u.x + b * v.x, centre.y + a * u.y + b * v.y, centre.z + a * u.z + b * v.z};
  };
  strata::Vec3 n{u.y * v.z - u.z * v.y, u.z * v.x - u.x * v.z, u.x * v.y - u.y * v.x};
  float len = std::sqrt(n.x * n.x + n.y * n.y + n.z * n.z);
  n = {n.x / len, n.y / len, n.z / len};
  uint32_t first = s.triangle_count();
  for (strata::Vec3 p : {at(-1, -1), at(1, -1), at(1, 1), at(-1, -1), at(1, 1), at(-1, 1)}) {
    s.positions.push_back(p);
    s.normals.push_back(n);
  }
  s.triangle_material.insert(s.triangle_material.end(), 2, material);
  s.objects.push_back({name, first, 2});
}

strata::Material material(const std::string& name, strata::Vec3 color, float alpha) {
  strata::Material m;
  m.name = name;
  m.color = color;
  m.alpha = alpha;
  m.specular = 0.3f;
  return m;
}

// Three transparent panes that intersect each other over an opaque floor: no order of whole
// objects is right everywhere, so only the exact method gets every pixel.
strata::Scene build_scene() {
  strata::Scene s;
  s.source = "two-methods example";
  s.width = 640;
  s.height = 480;
  s.camera.eye = {0.0f, 1.6f, 5.5f};
  s.camera.target = {0.0f, 0.2f, 0.0f};
  s.background = {0.05f, 0.05f, 0.08f, 1.0f};
  strata::Light sun;
  sun.direction = {-0.4f, -1.0f, -0.6f};
  s.lights.push_back(sun);
  s.materials = {material("floor", {0.7f, 0.7f, 0.65f}, 1.0f), material("red", {0.9f, 0.15f, 0.1f}, 0.55f),
                 material("green", {0.1f, 0.8f, 0.2f}, 0.45f), material("blue", {0.15f, 0.3f, 0.95f}, 0.6f)};
  add_quad(s, "floor", {0, -1, 0}, {3, 0, 0}, {0, 0, -3}, 0);
  add_quad(s, "red", {-0.3f, 0.2f, 0}, {1.2f, 0, 0.5f}, {0, 1, 0}, 1);
  add_quad(s, "green", {0.3f, 0.2f, 0.1f}, {1.2f, 0, -0.6f}, {0, 1, 0}, 2);
  add_quad(s, "blue", {0, 0.1f, 0.2f}, {1.1f, 0, 0}, {0, 0.6f, -0.9f}, 3);
  return s;
}

double median_frame_ms(strata::Renderer& r, const strata::RenderOptions& o, int repeats) {
  std::vector<double> ms;
  for (int i = 0; i < repeats; ++i) ms.push_back(r.render(o).stats.frame_ms);
  return strata::summarize(ms).median;
}

}  // namespace

int main(int argc, char** argv) {
  const std::string approx = argc > 1 ? argv[1] : "wboit";
  const std::string dir = argc > 2 ? argv[2] : ".";
  try {
    strata::Scene scene = build_scene();
    strata::Context ctx;                // PoCL's CPU device; the kernels build on the first frame
    strata::Renderer renderer(ctx, scene);  // one upload; every frame below reuses it

    strata::RenderOptions exact;
    exact.method = strata::Method::abuffer;
    strata::RenderOptions fast;
    fast.method = strata::parse_method(approx);  // the names `strata methods` lists

    strata::Frame a = renderer.render(exact);  // the first frame pays the program build
    strata::Frame b = renderer.render(fast);
    strata::ImageError err = strata::image_error(b.image, a.image);
    double exact_ms = median_frame_ms(renderer, exact, 5), fast_ms = median_frame_ms(renderer, fast, 5);

    std::printf("%dx%d, %u triangles, depth complexity up to %u, on %s\n", a.stats.width, a.stats.height,
                a.stats.triangles, a.stats.max_depth_complexity, a.stats.device.c_str());
    std::printf("  %-10s %8.3f ms (median of 5)\n", "abuffer", exact_ms);
    std::printf("  %-10s %8.3f ms (median of 5)  vs abuffer: RMSE %.5f, max %.4f, %.2f%% of pixels off by > 1/255\n",
                approx.c_str(), fast_ms, err.rmse, err.max_abs, 100.0 * err.over_1_255);
    strata::write_image(a.image, dir + "/exact.png");
    strata::write_image(b.image, dir + "/approx.png");

    // A camera orbit: only the camera changes, so no frame after the first rebuilds or uploads.
    for (int i = 0; i < 4; ++i) {
      strata::Camera c = scene.camera;
      double t = 0.25 * i;
      c.eye.x = float(5.5 * std::sin(t));
      c.eye.z = float(5.5 * std::cos(t));
      renderer.set_camera(c);
      strata::Frame f = renderer.render(exact);
      std::printf("  orbit %d: %.3f ms, program builds %u, scene bytes uploaded %llu\n", i, f.stats.frame_ms,
                  f.stats.program_builds, static_cast<unsigned long long>(f.stats.scene_upload_bytes));
      strata::write_image(f.image, dir + "/orbit-" + std::to_string(i) + ".png");
    }
    std::printf("  wrote exact.png, approx.png, orbit-0..3.png to %s\n", dir.c_str());
    return 0;
  } catch (const strata::Error& e) {
    std::fprintf(stderr, "strata-example-two-methods: %s (%s)\n", e.what(), strata::to_string(e.kind()));
    return 1;
  }
}
