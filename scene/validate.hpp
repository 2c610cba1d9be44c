// strata — the pieces of strata::validate (scene.hpp), for the Renderer's edits.
//
// Each piece throws strata::Error (ErrorKind::BadInput) with a one-line message that starts with
// `where` followed by the field, e.g. where "set_camera: camera" gives
// "set_camera: camera.fov_y_deg must be in (0, 180), got 0". validate(const Scene&) calls them
// with where = "<source>: camera", "<source>: materials[2]", ...; the Renderer's edits with
// "set_camera: camera", "set_material: materials[2]", ... So a scene and an edit are refused by
// the same code with the same words.
#pragma once

#include <cstddef>
#include <string>

#include "strata/scene.hpp"

namespace strata::detail {

void check_camera(const Camera& camera, const std::string& where);
void check_material(const Material& material, const std::string& where);
// The material's texture index against the scene's textures.
void check_material_texture(const Material& material, const Scene& scene, const std::string& where);
void check_texture(const Texture& texture, const std::string& where);
void check_light(const Light& light, const std::string& where);
// A mirror's own numbers and its object index (into scene.objects, which must have triangles).
void check_mirror(const Mirror& mirror, const Scene& scene, const std::string& where);
// The environment of `scene` (its dynamic object's centre, when that is the capture point).
void check_environment(const Environment& env, const Scene& scene, const std::string& where);
// The capture point of an environment with a box whose dynamic object's centre is `centre`
// (when the capture point is that centre): strictly inside the box.
void check_capture(const Environment& env, const Vec3& centre, const std::string& where);

// The centre of an object: the mean of its vertices (in double, rounded to float); (0, 0, 0)
// for an object without triangles. Needs a valid object range.
Vec3 object_centre(const Scene& scene, const Object& object);
// The same mean of `count` vertices.
Vec3 mean_of(const Vec3* vertices, size_t count);

}  // namespace strata::detail
