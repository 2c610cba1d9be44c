// strata — fragments as deep images and depth-layer figures.
//
//   strata::Fragments f = renderer.fragments({.width = 640, .height = 480});
//   strata::write_deep_exr(f, "frame-deep.exr");       // oiiotool frame-deep.exr --flatten -o flat.exr
//   strata::write_layer_images(f, "layers", 4);        // layers/layer-001.exr … layer-004.exr
//
// Both write every pixel's fragments in key order (depth, then key id), the order in which
// composite_exact composites them, so flattening the deep image front to back (or compositing the
// layers front to back with `over`) over a transparent background gives composite_exact(f, {}).
#pragma once

#include <optional>
#include <string>

#include "strata/error.hpp"
#include "strata/types.hpp"

namespace strata {

// OpenEXR's deepImageState (ImfDeepImageState.h), with the same values.
enum class DeepState { Messy = 0, Sorted = 1, NonOverlapping = 2, Tidy = 3 };

// The state write_deep_exr records for these fragments, per OpenEXR's definition of point samples
// (no ZBack) stored in key order: Tidy when within every pixel the depths strictly increase;
// Messy when some pixel holds fragments of equal depth (coplanar fragments of different
// primitives), since coincident point samples are neither "sorted" (which OpenEXR defines with a
// strict order) nor "non-overlapping". See write_deep_exr.
DeepState deep_state(const Fragments& fragments);

// Writes an OpenEXR deep scanline image (ZIPS compression): per pixel its fragments sorted by
// key, front to back, as point samples with FLOAT channels R, G, B, A (premultiplied linear) and
// Z (the window depth, the key's high 32 bits as a float). Row 0 is the top; the data and display
// windows are (0, 0)–(width − 1, height − 1). The header's deepImageState is deep_state(fragments).
// Whatever the state, samples are stored in key order, so a reader that composites them in stored
// order (OpenImageIO's flatten, `oiiotool --flatten`) reproduces composite_exact exactly up to
// float rounding. Throws strata::Error naming the file.
void write_deep_exr(const Fragments& fragments, const std::string& path);

// Reads a deep scanline EXR with channels R, G, B, A and Z (any pixel type; others are ignored)
// into fragments, samples in stored order. Key ids are not stored in the file: each key is
// (bits of Z as a float) << 32 | the sample's index within its pixel (0, 1, …), so a file written
// by write_deep_exr reads back with its order and depths intact, while the low 32 bits are sample
// indices, not key ids (primitive_of_key is empty). The data window's origin becomes pixel (0, 0). `stats` holds only
// the size, fragment count and depth complexities. Throws strata::Error naming the file.
Fragments read_deep_exr(const std::string& path);

// The deepImageState attribute of a deep EXR file, if it has one. Throws strata::Error naming the
// file.
std::optional<DeepState> read_deep_exr_state(const std::string& path);

// Writes the "depth layers" figures: layer k (1-based) holds, per pixel, the k-th fragment in key
// order (premultiplied linear RGBA; transparent (0, 0, 0, 0) where the pixel has fewer than k
// fragments), as `dir`/layer-001.exr, layer-002.exr, … (float linear EXR, strata::write_image).
// Writes min(max_layers, max depth complexity) layers, every layer when max_layers is 0; creates
// `dir` (and its parents) if missing. Returns the number of layers written. Throws strata::Error
// naming the directory or file.
int write_layer_images(const Fragments& fragments, const std::string& dir, int max_layers = 0);

}  // namespace strata
