// strata — textures as the kernels read them: every texture's mip chain in one pool of linear
// 16-bit RGBA texels, the per-texture records, and the same trilinear sample on the host
// (kernels/texture_sample.inc.cl) for the ray tracer. docs/textures.md describes the rules.
#pragma once

#include <cstdint>
#include <vector>

#include <glm/glm.hpp>

#include "shared.h"
#include "strata/scene.hpp"

namespace strata::detail {

struct TexturePool {
  std::vector<StTexture> textures;  // one per Scene::textures entry
  std::vector<uint32_t> texels;     // every level of every texture: 2 words a texel (shared.h)
  size_t bytes() const { return textures.size() * sizeof(StTexture) + texels.size() * sizeof(uint32_t); }
};

// Mip chains of the scene's textures: level 0 is the image; each next level halves both sides
// (to 1 at least) and box-filters the one above over each texel's footprint (2×2 texels; where a
// side is odd, n/m texels along it, the texels on a footprint's border split by overlap), in linear light with colours
// weighted by alpha. Level 0 is the image decoded (sRGB to linear where it is sRGB-encoded); every
// level is stored rounded to the nearest 16-bit value in linear light, colour straight.
TexturePool build_texture_pool(const std::vector<Texture>& textures);

// The index in TexturePool::texels of texel (x, y)'s first word (r | g << 16; b | a << 16 is the
// next) on a level of `texture`; x in -1 … width, y in -1 … height (the border, shared.h).
size_t texel_word(const StTexture& texture, uint32_t level, int x, int y);

// The device bytes build_texture_pool would produce, without building it (the memory budget's
// check before any work).
size_t texture_pool_bytes(const std::vector<Texture>& textures);

// The linear 16-bit value of an 8-bit channel: sRGB-decoded (when `srgb`) in double, rounded.
uint16_t linear16(uint8_t byte, bool srgb);

// kernels/texture.h's trilinear sample: straight linear RGBA of texture `index` at (s, t) with the
// given derivatives along the image's x and y; the kernels' bits for the same inputs.
glm::vec4 sample_texture(const TexturePool& pool, uint32_t index, float s, float t, float dsdx, float dtdx, float dsdy,
                         float dtdy);

}  // namespace strata::detail
