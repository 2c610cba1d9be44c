// strata — environment maps: loading lat-long, cube and sphere maps, and converting between them
// on the OpenCL device. Conventions (axes, face order and orientation, the lat-long mapping, the
// sphere-map formula and its singular direction) are in docs/environment-maps.md.
//
//   strata::Context ctx;
//   strata::EnvironmentMap pano = strata::load_latlong_map("studio.exr");
//   strata::EnvironmentMap cube = strata::latlong_to_cube(ctx, pano, 256);
//   strata::EnvironmentMap ball = strata::cube_to_sphere(ctx, cube, 512);
#pragma once

#include <array>
#include <string>
#include <vector>

#include "strata/scene.hpp"

namespace strata {

class Context;

// EnvironmentMap is declared in strata/scene.hpp (a scene carries one).

const char* kind_name(EnvironmentMap::Kind kind);

// Throws strata::Error (starting with `what`) unless the sizes and the texel count agree.
void validate(const EnvironmentMap& map, const std::string& what = "environment map");

// --- loading (OpenImageIO; 8-bit files are decoded from sRGB, float files are linear) ---------
// Every error is a strata::Error that names the file.

// An equirectangular image (.exr, .hdr, ...), normally 2:1.
EnvironmentMap load_latlong_map(const std::string& path);
// Six square images of one size, in the order +x, −x, +y, −y, +z, −z, each in OpenGL's face
// orientation.
EnvironmentMap load_cube_map(const std::array<std::string, 6>& face_paths);
// One cross image: 4:3 is the horizontal cross, 3:4 the vertical one (its −z face is stored
// rotated by 180°); see docs/environment-maps.md for the layouts.
EnvironmentMap load_cube_map(const std::string& cross_path);
// A mirrored-ball image (square). Its texels outside the unit disc are replaced by the rim
// colour, the value at −z extrapolated from the texels near the rim, which lookups near −z read.
EnvironmentMap load_sphere_map(const std::string& path);

// --- converting on the device -------------------------------------------------------------------
// Every texel of the result takes the bilinear (for cubes: seamless) sample of `source` in the
// direction of the texel's centre; sphere-map texels outside the unit disc take the source's value at
// −z (the rim's direction), the rim colour that lookups near −z read.

EnvironmentMap convert_environment(Context& ctx, const EnvironmentMap& source, EnvironmentMap::Kind kind,
                                   int width, int height);
EnvironmentMap latlong_to_cube(Context& ctx, const EnvironmentMap& latlong, int face_size);
EnvironmentMap cube_to_sphere(Context& ctx, const EnvironmentMap& cube, int size);
EnvironmentMap latlong_to_sphere(Context& ctx, const EnvironmentMap& latlong, int size);

// Bilinear samples of `map` in the given directions (need not be unit length), on the device.
std::vector<Vec4> sample_environment(Context& ctx, const EnvironmentMap& map, const std::vector<Vec3>& directions);

}  // namespace strata
