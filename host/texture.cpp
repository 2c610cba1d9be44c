// strata — texture mip chains and the host's trilinear sample (texture.hpp).
// Compiled with -ffp-contract=off: kernels/texture.h gives the kernels' bits only without fused
// multiply-adds.
#include "texture.hpp"

#include <algorithm>
#include <cmath>
#include <cstring>

#include "strata/error.hpp"

namespace strata::detail {

// clang-format off
#include "texture.h"
// clang-format on

namespace {

double srgb_to_linear(double c) { return c <= 0.04045 ? c / 12.92 : std::pow((c + 0.055) / 1.055, 2.4); }


uint32_t to16(double v) { return uint32_t(std::lround(std::clamp(v, 0.0, 1.0) * 65535.0)); }

int levels_of(int w, int h) {
  int n = 1;
  while ((w > 1 || h > 1) && n < ST_MAX_TEXTURE_LEVELS) {
    w = std::max(w / 2, 1);
    h = std::max(h / 2, 1);
    ++n;
  }
  return n;
}

// The source texels (index, weight) a texel of the next level averages along one side of n
// texels, m = max(n / 2, 1) of them: the box [x·n/m, (x + 1)·n/m), each texel weighted by its
// overlap (two halves and a whole one where n is odd).
using Footprint = std::vector<std::pair<int, double>>;
std::vector<Footprint> footprints(int n, int m) {
  std::vector<Footprint> f(static_cast<size_t>(m));
  for (int x = 0; x < m; ++x) {
    double a = double(x) * n / m, b = double(x + 1) * n / m;
    for (int i = int(std::floor(a)); i < int(std::ceil(b)) && i < n; ++i) {
      double o = std::min(b, i + 1.0) - std::max(a, double(i));
      if (o > 0) f[size_t(x)].push_back({i, o * m / n});
    }
  }
  return f;
}

uint32_t wrap_bits(TextureWrap w) {
  switch (w) {
    case TextureWrap::ClampToEdge: return ST_TEX_WRAP_CLAMP;
    case TextureWrap::MirroredRepeat: return ST_TEX_WRAP_MIRROR;
    default: return ST_TEX_WRAP_REPEAT;
  }
}

// The texel a level of n texels stores at index i in -1 … n along a side whose wrap is `mode`:
// past an edge, the one across it (repeat) or the edge texel itself (clamp, mirror); OpenGL's
// wrap of texel indices, which the kernels then need not apply.
int border_source(int i, int n, int mode) {
  if (i < 0) return mode == int(ST_TEX_WRAP_REPEAT) ? n - 1 : 0;
  if (i >= n) return mode == int(ST_TEX_WRAP_REPEAT) ? 0 : n - 1;
  return i;
}

}  // namespace

size_t texel_word(const StTexture& texture, uint32_t level, int x, int y) {
  const size_t w = size_t(std::max(int(texture.width >> level), 1));
  return 2 * (size_t(texture.offset[level]) + size_t(y + 1) * (w + 2) + size_t(x + 1));
}

uint16_t linear16(uint8_t byte, bool srgb) {
  double v = byte / 255.0;
  return uint16_t(to16(srgb ? srgb_to_linear(v) : v));
}

size_t texture_pool_bytes(const std::vector<Texture>& textures) {
  size_t texels = 0;
  for (const Texture& t : textures) {
    int w = t.width, h = t.height;
    for (int l = 0, n = levels_of(w, h); l < n; ++l, w = std::max(w / 2, 1), h = std::max(h / 2, 1))
      texels += size_t(w + 2) * size_t(h + 2);  // with the border
  }
  return textures.size() * sizeof(StTexture) + texels * 2 * sizeof(uint32_t);
}

TexturePool build_texture_pool(const std::vector<Texture>& textures) {
  TexturePool pool;
  pool.texels.reserve((texture_pool_bytes(textures) - textures.size() * sizeof(StTexture)) / sizeof(uint32_t));
  // one level's texels (2 words each, row-major), stored with its border: a texel each side, the
  // neighbour the wrap reads past that edge (shared.h)
  std::vector<uint32_t> level;
  auto push = [&](uint32_t r, uint32_t g, uint32_t b, uint32_t a) {
    level.push_back(r | g << 16);
    level.push_back(b | a << 16);
  };
  for (const Texture& tex : textures) {
    StTexture rec{};
    rec.width = tex.width;
    rec.height = tex.height;
    rec.levels = uint32_t(levels_of(tex.width, tex.height));
    rec.flags = wrap_bits(tex.wrap_s) | wrap_bits(tex.wrap_t) << 2 | (tex.srgb ? ST_TEX_SRGB : 0u);
    // level 0 as given, and a linear, alpha-weighted working copy for the levels below it
    int w = tex.width, h = tex.height;
    std::vector<double> cur(tex.texel_count() * 4);
    for (size_t i = 0; i < tex.texel_count(); ++i) {
      double a = tex.rgba[4 * i + 3] / 255.0;
      for (int c = 0; c < 3; ++c) {
        double v = tex.rgba[4 * i + size_t(c)] / 255.0;
        cur[4 * i + size_t(c)] = (tex.srgb ? srgb_to_linear(v) : v) * a;
      }
      cur[4 * i + 3] = a;
    }
    for (uint32_t l = 0; l < rec.levels; ++l) {
      // texel indices (and their word indices, twice as large) stay below 2^31
      if (pool.texels.size() / 2 > (size_t(1) << 31) - size_t(w + 2) * size_t(h + 2))
        throw Error("textures: more than 2^31 texels with their mip levels", ErrorKind::BadInput);
      rec.offset[l] = uint32_t(pool.texels.size() / 2);
      level.clear();
      if (l == 0) {
        const uint8_t* p = tex.rgba.data();
        for (size_t i = 0; i < tex.texel_count(); ++i, p += 4)
          push(linear16(p[0], tex.srgb), linear16(p[1], tex.srgb), linear16(p[2], tex.srgb), linear16(p[3], false));
      } else {
        for (size_t i = 0; i < size_t(w) * size_t(h); ++i) {
          const double* q = &cur[4 * i];
          double a = q[3];
          auto straight = [&](int c) { return a > 0 ? q[c] / a : 0.0; };
          push(to16(straight(0)), to16(straight(1)), to16(straight(2)), to16(a));
        }
      }
      const int ws = int(rec.flags & 3u), wt = int((rec.flags >> 2) & 3u);
      for (int y = -1; y <= h; ++y) {
        const size_t row = size_t(border_source(y, h, wt)) * size_t(w);
        for (int x = -1; x <= w; ++x) {
          const size_t i = 2 * (row + size_t(border_source(x, w, ws)));
          pool.texels.push_back(level[i]);
          pool.texels.push_back(level[i + 1]);
        }
      }
      if (l + 1 == rec.levels) break;
      int nw = std::max(w / 2, 1), nh = std::max(h / 2, 1);
      std::vector<double> next(size_t(nw) * size_t(nh) * 4, 0.0);
      const std::vector<Footprint> fx = footprints(w, nw), fy = footprints(h, nh);
      for (int y = 0; y < nh; ++y)
        for (int x = 0; x < nw; ++x) {
          double* d = &next[(size_t(y) * size_t(nw) + size_t(x)) * 4];
          for (const auto& [yy, wy] : fy[size_t(y)])
            for (const auto& [xx, wx] : fx[size_t(x)]) {
              const double* q = &cur[(size_t(yy) * size_t(w) + size_t(xx)) * 4];
              for (int c = 0; c < 4; ++c) d[c] += wy * wx * q[c];
            }
        }
      cur = std::move(next);
      w = nw;
      h = nh;
    }
    pool.textures.push_back(rec);
  }
  return pool;
}

glm::vec4 sample_texture(const TexturePool& pool, uint32_t index, float s, float t, float dsdx, float dtdx, float dsdy,
                         float dtdy) {
  float out[4];
  st_texture_sample1(&pool.textures.at(index), pool.texels.data(), s, t, dsdx, dtdx, dsdy, dtdy, out);
  return {out[0], out[1], out[2], out[3]};
}

}  // namespace strata::detail
