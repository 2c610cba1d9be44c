// strata — scenes: camera, image, lights, materials and a world-space triangle soup.
//
// A Scene is what every method renders. Loaders (JSON scene files, OBJ/MTL and glTF meshes,
// built-in primitives) flatten objects into one triangle list in world space, in a fixed order:
// objects in file order, each object's triangles in mesh order. The triangle index addresses a
// triangle (positions, normals, material, objects); the depth key (depth, id) does not use it:
// its id is the triangle's key id (key_ids below), a rank by content, so that reordering the
// list changes no result of the exact methods.
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

namespace strata {

struct Vec3 {
  float x = 0, y = 0, z = 0;
};
struct Vec4 {
  float x = 0, y = 0, z = 0, w = 0;
};
struct Vec2 {
  float x = 0, y = 0;
};

struct Camera {
  Vec3 eye{0, 0, 5};
  Vec3 target{0, 0, 0};
  Vec3 up{0, 1, 0};
  float fov_y_deg = 45.0f;  // vertical field of view
  float near = 0.1f;
  float far = 100.0f;
};

enum class ShadingModel : uint32_t { Unlit = 0, Phong = 1 };

// How a texture coordinate outside [0, 1] is brought back (glTF's sampler wrap modes).
enum class TextureWrap : uint32_t { Repeat = 0, ClampToEdge = 1, MirroredRepeat = 2 };

// An 8-bit RGBA image that materials sample (docs/textures.md): row 0 is the top row, texture
// coordinate (0, 0) its top-left corner and (1, 1) its bottom-right (glTF's convention; loaders
// convert other conventions). Colour channels are sRGB-encoded when `srgb` (base-colour
// textures), else linear; alpha is linear and straight (not premultiplied). The renderer
// samples it bilinearly between the two nearest levels of its mip chain (trilinear), built on
// upload from this image in linear light.
struct Texture {
  std::string name;  // the file it came from, for messages
  int width = 0;
  int height = 0;
  std::vector<uint8_t> rgba;  // width·height·4 bytes, row-major
  bool srgb = true;
  TextureWrap wrap_s = TextureWrap::Repeat;  // along u (the image's x)
  TextureWrap wrap_t = TextureWrap::Repeat;  // along v (the image's y, downwards)

  size_t texel_count() const { return size_t(width) * size_t(height); }
};

// Straight (non-premultiplied) linear colour; alpha is opacity.
struct Material {
  std::string name;
  ShadingModel model = ShadingModel::Phong;
  Vec3 color{0.8f, 0.8f, 0.8f};
  float alpha = 1.0f;
  float ambient = 0.1f;     // k_a: times the colour
  float diffuse = 0.9f;     // k_d: times the colour
  float specular = 0.0f;    // k_s: white highlight
  float shininess = 32.0f;  // Phong exponent
  float reflectivity = 0.0f;
  // A base-colour texture: an index into Scene::textures, or -1 for none. Its texel at the
  // fragment's texture coordinate (Scene::uvs) multiplies `color` and `alpha` (glTF's
  // baseColorFactor times baseColorTexture).
  int32_t texture = -1;
  // Alpha testing (glTF alphaMode MASK): with alpha_cutoff >= 0 a fragment's alpha (alpha times
  // the texel's) becomes 1 where it is >= alpha_cutoff and 0 elsewhere, so the material is
  // either opaque or absent at each pixel; < 0 (the default) blends with the alpha as it is.
  float alpha_cutoff = -1.0f;
  // Coloured transmission (tinted glass): the filter colour of what passes. A fragment lets
  // (1 − alpha)·transmittance of what is behind it through, per channel, while alpha still
  // scales its own colour; (1, 1, 1), the default, is plain alpha blending. Each in [0, 1].
  Vec3 transmittance{1.0f, 1.0f, 1.0f};
  // Whether the transmittance is not white: only then do the kernels model colour per channel.
  bool tinted() const { return transmittance.x != 1.0f || transmittance.y != 1.0f || transmittance.z != 1.0f; }
  // Glossy reflection (docs/reflections.md, "Glossy reflections"), for reflectivity > 0:
  // `roughness` in [0, 1] is the GGX lobe's perceptual roughness (α = roughness²) of what the
  // material reflects; 0 is a perfect mirror. `f0` is the Schlick Fresnel reflectance at normal
  // incidence per channel, in [0, 1]; negative (the default) means none given: the reflected
  // weight is `reflectivity` at every angle. With f0 given it is reflectivity · F, F the
  // split-sum Fresnel term f0·A + B (Schlick's f0 + (1 − f0)(1 − n·v)⁵ at roughness 0).
  float roughness = 0.0f;
  Vec3 f0{-1.0f, -1.0f, -1.0f};
  bool has_f0() const { return f0.x >= 0.0f; }
};

enum class LightType : uint32_t { Directional = 0, Point = 1 };

struct Light {
  LightType type = LightType::Directional;
  Vec3 direction{0, 0, -1};  // directional: the direction light travels (towards the scene)
  Vec3 position{0, 0, 0};    // point
  Vec3 color{1, 1, 1};
};

// Triangles [first_triangle, first_triangle + triangle_count) of the scene's list.
struct Object {
  std::string name;
  uint32_t first_triangle = 0;
  uint32_t triangle_count = 0;
};

// A planar reflector (planar reflection masked by a stencil): the object's pixels show
// the scene mirrored in the plane, blended over the object's own colour.
struct Mirror {
  uint32_t object = 0;        // the reflector: an index into Scene::objects
  Vec3 point{0, 0, 0};        // a point of the plane
  Vec3 normal{0, 1, 0};       // unit normal, pointing to the side the reflection is seen from
  float reflectivity = 0.8f;  // the reflection's weight over the reflector's own colour
  // The GGX lobe's perceptual roughness (α = roughness²) the reflection is filtered by; 0 is a
  // perfect mirror. docs/reflections.md, "Rough mirrors".
  float roughness = 0.0f;
};

// Linear, premultiplied RGBA float texels; row 0 of every image is its top row.
struct EnvironmentMap {
  // The values are the kernels' ST_ENV_* constants (kernels/envmap.cl).
  enum Kind { LatLong = 0, Cube = 1, Sphere = 2 };
  Kind kind = LatLong;
  // LatLong, Sphere: the image size. Cube: the size of one (square) face, width == height.
  int width = 0;
  int height = 0;
  // LatLong, Sphere: width·height texels. Cube: six faces of width·width texels in the order
  // +x, −x, +y, −y, +z, −z, each oriented as OpenGL's cube-map faces (row 0 = t = 0).
  std::vector<float> rgba;

  size_t texel_count() const { return size_t(width) * size_t(height) * (kind == Cube ? 6u : 1u); }
};

// The scene's distant surroundings: what reflective materials (reflectivity > 0) reflect, by
// environment mapping when rasterized and by their miss direction when ray traced.
struct Environment {
  bool present = false;
  std::string source;     // the file(s) it came from
  EnvironmentMap map;
  float intensity = 1.0f; // a multiplier of the map's colours
  // A dynamic cube map (the surroundings as a viewer inside the scene sees them): rendered by
  // strata from the centre of object `dynamic_object`, leaving that object out, with faces of
  // `dynamic_size` pixels; generated on the first frame of a Renderer and kept (the scene is
  // static).
  bool dynamic = false;
  uint32_t dynamic_object = 0;
  int dynamic_size = 128;
  // Parallax correction (box projection): the map shows the inside of the axis-aligned box
  // [box_min, box_max] (a room) as seen from the capture point; reflective materials then look
  // the map up from the capture point towards where their reflected ray leaves the box
  // (RenderOptions::envmap_box turns it off). Needs box_min < box_max on every axis.
  bool box = false;
  Vec3 box_min{0, 0, 0}, box_max{0, 0, 0};
  // Where the map was captured (a dynamic map: rendered from): `capture` when capture_set, else
  // the dynamic object's centre (the mean of its vertices), else the box's centre. With a box it
  // must lie strictly inside it.
  bool capture_set = false;
  Vec3 capture{0, 0, 0};
};

struct Scene {
  std::string source = "<memory>";  // file the scene came from, for messages
  Camera camera;
  int width = 1024;
  int height = 768;
  Vec4 background{0, 0, 0, 0};  // straight linear RGBA
  std::vector<Light> lights;
  std::vector<Material> materials;
  std::vector<Object> objects;
  std::vector<Mirror> mirrors;
  Environment environment;

  // Triangle soup in world space: triangle t has vertices 3t, 3t+1, 3t+2 (counter-clockwise
  // seen from its front side), one normal per vertex, one material index.
  std::vector<Vec3> positions;
  std::vector<Vec3> normals;
  std::vector<uint32_t> triangle_material;
  // Texture coordinates, one per vertex like the normals (3 per triangle), or empty: then every
  // vertex has (0, 0), which is all a scene without textures needs.
  std::vector<Vec2> uvs;
  std::vector<Texture> textures;

  uint32_t triangle_count() const { return static_cast<uint32_t>(triangle_material.size()); }
};

// The key id of every triangle (docs/rasterization.md §6): the id of its fragments' depth key
// (depth bits << 32 | key id), which breaks ties between equal depths. It is the triangle's rank
// in a canonical order of the scene's triangles by what the kernels read of them: its three
// vertex positions (in the order listed), then its three normals, then its material's parameters
// (colour, alpha, model, ambient, diffuse, specular, shininess, reflectivity, texture index,
// alpha cut-off; not its name or index), then its three texture coordinates, each float compared as its unsigned 32-bit pattern, lexicographically. Triangles equal
// in all of that (whose fragments are identical) are ranked by index. So key_ids of a reordered
// triangle list is the same ids reordered with it, except that such identical triangles may trade
// ids; the key, and the exact methods' images, do not depend on the list's order (where identical
// triangles belong to different objects, what depends on the object — a mirror's stencil, a
// dynamic environment's skipped object — can). A triangle listed with its vertices rotated ((b, c, a) for
// (a, b, c)) is different content and may rank differently: its setup takes another vertex as
// the planes' origin and may round differently. The ids are 0 .. n − 1, a permutation;
// O(n log n). Throws strata::Error for inconsistent arrays or material indices out of range.
std::vector<uint32_t> key_ids(const Scene& scene);

// Checks a scene as strata renders it: the one validation that the scene loader, the Renderer's
// constructor and (piece by piece) the Renderer's edits run, so that a scene built in code is
// refused exactly where a loaded one would be. Throws strata::Error with ErrorKind::BadInput,
// one line naming the scene's source and the field, e.g.
//   "<memory>: objects[0].triangle_count is 5: triangles 2 .. 6 run past the scene's 4 triangles"
// What it checks:
//   width, height       in [1, 8192] (ST_MAX_IMAGE_SIDE)
//   background          finite, non-negative, alpha in [0, 1]
//   camera              eye, target, up finite; fov_y_deg in (0, 180); near finite and > 0; far
//                       finite and > near; up non-zero; target != eye; up not parallel to
//                       target − eye; the view-projection finite in float at every image shape
//   triangles           positions and normals 3 per entry of triangle_material; at most 2^31
//                       triangles; every triangle_material[t] < materials.size(); normals finite
//   materials[i]        model Unlit or Phong; color finite, >= 0; alpha, reflectivity in [0, 1];
//                       ambient, diffuse, specular, shininess finite, >= 0; alpha_cutoff
//                       finite, <= 1; texture -1 or < textures.size(); roughness in [0, 1];
//                       f0 finite, either none (f0.x < 0) or in [0, 1] per channel
//   uvs                 empty or 3 per triangle, finite
//   textures[i]         sides in [1, 16384] (ST_MAX_TEXTURE_SIDE), 4 bytes per texel, known wraps
//   lights[i]           type Directional or Point; color finite, >= 0; a directional light's
//                       direction finite and non-zero; a point light's position finite
//   objects[i]          first_triangle + triangle_count <= the triangle count (objects may be
//                       empty, may overlap, and need not cover every triangle)
//   mirrors[i]          object < objects.size() and that object has triangles; point finite;
//                       normal a finite unit vector (within 1e-3); reflectivity in [0, 1]
//   environment         (when present) intensity in [0, 1e6]; a map of a known kind, sides in
//                       [1, 16384], a cube's square, 4 finite floats per texel (a dynamic map may
//                       be empty until rendered; when given it is a cube); dynamic_object <
//                       objects.size(), dynamic_size in [4, 2048]; box_min < box_max, finite;
//                       capture only with a box or a dynamic map, finite, strictly inside the
//                       box; without capture, a dynamic object's centre (the capture point)
//                       finite and, with a box, strictly inside it
// Not refused: non-finite vertex positions. A triangle with a NaN or infinite coordinate is
// dropped by setup and counted in FrameStats::nan (docs/reliability.md); the scene loader never
// makes one (it refuses transforms that overflow), and set_object_transform refuses a matrix
// that takes a finite vertex beyond the float range. Nor does it check that a mirror's object
// lies in the mirror's plane (the loader does, for the scenes it reads).
void validate(const Scene& scene);

// What a load may do besides reading the file (the command line's --camera, --environment and
// --allow-empty).
struct LoadOptions {
  // A scene with no drawable triangle (none with a non-zero area and a material that can show)
  // is an error unless this is set.
  bool allow_empty = false;
  // The camera of a glTF (or other mesh) file to view it from: its index in the file's camera
  // list or its node's name; empty: the JSON scene's own camera if it gives one, else the file's
  // first camera, else one framed on the scene's bounds. A camera the file does not have is an
  // error listing the cameras it has.
  std::string camera;
  // An environment map file (an equirectangular .exr or .hdr, as the JSON environment key's
  // "latlong") given to the scene, replacing the scene's own; empty: none.
  std::string environment;
  // The image size the scene will be rendered at, when it is not the file's own (both > 0; 0: the
  // file's): it becomes the scene's image size, so that a camera framed on the scene (a mesh file
  // without one) fits this aspect rather than the file's. The CLI's --size sets it.
  int width = 0, height = 0;
};

// Loads a scene file (docs/scene-format.md): a JSON scene, or a mesh file that is a scene by
// itself: glTF 2.0 (.gltf, .glb, or any file that is glTF by its content), OBJ/MTL or another
// format Assimp reads, with its cameras, lights, materials and textures. Meshes and images are
// resolved relative to the file. Throws strata::Error naming the file and the place
// (line:column) of the problem; the scene it returns has passed validate() (which names the
// field where the file gives no position). Features a file holds that strata does not import
// are one warning on stderr per kind.
Scene load_scene(const std::string& path, const LoadOptions& options = {});

// Parses a JSON scene from text; `origin` names it in messages and `base_dir` resolves meshes.
Scene parse_scene(const std::string& json_text, const std::string& origin,
                  const std::string& base_dir, const LoadOptions& options = {});

// The built-in demo scene: overlapping and intersecting transparent objects on an opaque floor.
// Needs no files.
Scene default_scene();

// The JSON text of the built-in demo scene (what `default_scene()` parses).
const char* default_scene_json();

}  // namespace strata
