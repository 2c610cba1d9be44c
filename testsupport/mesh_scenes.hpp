// strata benchmarks — real meshes from Debian packages as transparency scenes, and a mesh
// scaling series built from them (docs/benchmark.md, "Meshes"). Every triangle is unlit with
// alpha 0.35, in one of eight colours (triangle t has colour t % 8, so that the order of the
// fragments shows in the image); the background is transparent black.
#pragma once

#include <string>
#include <vector>

#include "strata/scene.hpp"

namespace strata::bench {

// Debian's glmark2-data and python-kivy-examples; a missing file is a strata::Error naming the package.
extern const char* const kBunnyObj;    // /usr/share/glmark2/models/bunny.obj, 69,666 triangles
extern const char* const kSuzanneObj;  // /usr/share/kivy-examples/3Drendering/monkey.obj, 3,936

// The Stanford bunny, `copies` times (1, 2, 4, 8, 16, ...) on a grid of columns x rows (as square
// as possible, more columns), 1.4 apart (the bunny is 2 wide: neighbours overlap on screen), each
// copy 0.5 further back than the previous one, seen from bench/suite.cpp's bunny camera
// ((0.4, 0.5, 3) looking at the origin, 45°, near 0.5, far 10) moved back and scaled with the
// grid so that every copy stays in view. copies = 1 is the plain bunny.
Scene bunny_grid(int copies, int width, int height);

// Blender's Suzanne as python-kivy-examples ships it (3,936 triangles), each triangle split
// `subdivisions` times into four at its edge midpoints (flat: the surface does not move), seen
// from suite.cpp's Suzanne camera ((0.6, 0.4, 3.6), 45°, near 0.5, far 10).
Scene suzanne(int subdivisions, int width, int height);

// The mesh series of strata-raster-bench: names and scenes, smallest first.
struct MeshCase {
  std::string name;
  int copies = 0;        // bunny_grid copies, or 0 for suzanne
  int subdivisions = 0;  // suzanne subdivisions
};
std::vector<MeshCase> mesh_series();
Scene make_mesh_scene(const MeshCase& c, int width, int height);

}  // namespace strata::bench
