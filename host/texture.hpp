// strata — textures as the kernels read them: every texture's mip chain in one pool of 32-bit
// texels, the per-texture records, the decode table, and the same trilinear sample on the host
// (kernels/texture.h) for the ray tracer. docs/textures.md describes the rules.
#pragma once

#include <cstdint>
#include <vector>

#include <glm/glm.hpp>

#include "shared.h"
#include "strata/scene.hpp"

namespace strata::detail {

struct TexturePool {
  std::vector<StTexture> textures;  // one per Scene::textures entry
  std::vector<uint32_t> texels;     // every level of every texture
  size_t bytes() const { return textures.size() * sizeof(StTexture) + texels.size() * sizeof(uint32_t); }
};

// Mip chains of the scene's textures: level 0 is the image; each next level halves both sides
// (to 1 at least) and box-filters the one above over each texel's footprint (2×2 texels; where a
// side is odd, n/m texels along it, the texels on a footprint's border split by overlap), in linear light with colours
// weighted by alpha; bytes are rounded to nearest (sRGB-encoded where the texture is).
TexturePool build_texture_pool(const std::vector<Texture>& textures);

// The device bytes build_texture_pool would produce, without building it (the memory budget's
// check before any work).
size_t texture_pool_bytes(const std::vector<Texture>& textures);

// kernels/texture.h's decode table (ST_TEX_DECODE_ENTRIES floats): sRGB byte → linear, then
// byte / 255, each rounded once from double.
const std::vector<float>& texture_decode_table();

// kernels/texture.h's trilinear sample: straight linear RGBA of texture `index` at (s, t) with the
// given derivatives along the image's x and y; the kernels' bits for the same inputs.
glm::vec4 sample_texture(const TexturePool& pool, uint32_t index, float s, float t, float dsdx, float dtdx, float dsdy,
                         float dtdy);

}  // namespace strata::detail
