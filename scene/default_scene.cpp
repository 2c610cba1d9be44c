// The built-in demo scene: what `strata render` shows without a scene file.
#include "strata/scene.hpp"

namespace strata {

const char* default_scene_json() {
  return R"json({
  // Intersecting transparent objects over an opaque floor: every exact method must agree here,
  // and sorting per object (or by depth only) visibly fails where the shapes cut each other.
  "camera": {"eye": [0.6, 3.4, 7.0], "target": [0, 1.0, 0], "up": [0, 1, 0],
             "fov_y_deg": 40, "near": 0.5, "far": 30},
  "image": {"width": 1024, "height": 768, "background": [0.05, 0.06, 0.09, 1]},
  "lights": [
    {"type": "directional", "direction": [-0.4, -1.0, -0.6], "color": [0.9, 0.9, 0.85]},
    {"type": "point", "position": [3, 4, 3], "color": [1, 0.95, 0.9], "intensity": 0.6}
  ],
  "objects": [
    {"name": "floor", "primitive": {"type": "plane", "size": [12, 12]},
     "material": {"color": [0.45, 0.45, 0.43], "alpha": 1}},
    {"name": "red sphere", "primitive": {"type": "sphere", "radius": 1.0, "segments": 48, "rings": 24},
     "transform": {"translate": [0, 1.05, 0]},
     "material": {"color": [0.9, 0.12, 0.1], "alpha": 0.5, "specular": 0.5, "shininess": 48}},
    {"name": "blue box", "primitive": {"type": "box", "size": [1.3, 1.3, 1.3]},
     "transform": {"translate": [1.0, 0.9, 0.5], "rotate_deg": [0, 35, 20]},
     "material": {"color": [0.1, 0.3, 0.95], "alpha": 0.4, "specular": 0.3}},
    {"name": "green torus", "primitive": {"type": "torus", "major_radius": 1.15, "minor_radius": 0.25},
     "transform": {"translate": [-0.4, 1.1, 0.3], "rotate_deg": [70, 0, 15]},
     "material": {"color": [0.1, 0.85, 0.2], "alpha": 0.6, "specular": 0.4}},
    {"name": "amber quad", "primitive": {"type": "quad", "size": [2.4, 1.8]},
     "transform": {"translate": [-1.3, 1.0, -0.9], "rotate_deg": [0, 35, 0]},
     "material": {"model": "unlit", "color": [1.0, 0.7, 0.1], "alpha": 0.35}},
    {"name": "cyan quad", "primitive": {"type": "quad", "size": [2.2, 1.6]},
     "transform": {"translate": [1.2, 1.1, -0.7], "rotate_deg": [0, -40, 0]},
     "material": {"color": [0.1, 0.8, 0.9], "alpha": 0.3}}
  ]
}
)json";
}

}  // namespace strata
