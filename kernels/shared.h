/* strata — definitions shared by the OpenCL kernels and the host.
 *
 * Plain C, included by kernels/ (OpenCL C) and host/ (C++). Structs hold 16-, 32- and 64-bit
 * scalars, each at a multiple of its size, so that both compilers lay them out identically
 * (checked by static_assert on the host). See docs/rasterization.md for what the fields mean. */
#ifndef STRATA_SHARED_H
#define STRATA_SHARED_H

#ifdef __OPENCL_C_VERSION__
typedef short st_i16;
typedef int st_i32;
typedef uint st_u32;
typedef long st_i64;
typedef ulong st_u64;
#else
#include <cstdint>
typedef int16_t st_i16;
typedef int32_t st_i32;
typedef uint32_t st_u32;
typedef int64_t st_i64;
typedef uint64_t st_u64;
#endif

/* Screen tiles: each owns 16×16 pixels; a tile row is one 16-wide vector in the kernels. */
#define ST_TILE 16
#define ST_TILE_SHIFT 4

/* Fixed point: 8 sub-pixel bits; guard band ±16384 pixels around the image centre. */
#define ST_SUBPIXEL_BITS 8
#define ST_GUARD_BAND_PX 16384.0f
#define ST_MAX_IMAGE_SIDE 8192
#define ST_MAX_TEXTURE_SIDE 16384
#define ST_MAX_CLIP_TRIANGLES 8  /* 7 from the six planes, 8 with a mirror's plane */
#define ST_MAX_CLIP_VERTICES 10  /* 9 from the six planes, 10 with a mirror's plane */

/* Per-pixel "no fragment" marker for setup indices. */
#define ST_NONE 0xFFFFFFFFu

/* Setup counters (one st_u32 each in the stats buffer). */
#define ST_STAT_CLIPPED 0
#define ST_STAT_CULLED 1
#define ST_STAT_DEGENERATE 2
#define ST_STAT_NAN 3
#define ST_STAT_COUNT 4

/* Setup flags: the low bit of StSetupTri::id_flags (and the per-key-id flags of setup_count). */
#define ST_FLAG_BACK_FACING 1u
#define ST_FLAG_BITS 1
/* Key ids are below 2^31: they share a 32-bit word with the flag bit. */
#define ST_MAX_KEY_IDS 0x80000000u

/* One accepted triangle after clipping, snapping and orientation, as the rasterizer sees it:
 * 64 bytes, one cache line, all that a tile walk reads (the box, the edges, the depth plane, the
 * key id): a bin entry costs the walk one line. The edges are kept as the snapped vertices they
 * run between (common.cl record_edge: E(i, j) = A·i + B·j + K, exact in 64 bits, computed where a
 * walk needs it), not as the three 64-bit constants and six steps they give (48 bytes). What only
 * shading reads, the barycentric planes, is StTriPlanes, in an array of its own. */
#define ST_CENTRES_KNOWN 16u /* StSetupTri::centres: bits 0 … 3 hold the box's covered centres */
#define ST_EDGE_BIAS_SHIFT 5 /* StSetupTri::centres bit 5 + e: edge e's top-left bias (1 unless a top or left edge) */
typedef struct {
  st_i16 bbox[4];        /* min x, min y, max x, max y: inclusive pixels, clamped to the image */
  float ox, oy;          /* vertex 0 in pixels (X[0] / 256, Y[0] / 256): the planes' origin */
  float z0, zx, zy;      /* window depth plane */
  st_u32 id_flags;       /* key id << ST_FLAG_BITS | ST_FLAG_*: the key id is the id of the depth
                            key (the source triangle's canonical rank, docs/rasterization.md §6) */
  st_u32 centres;        /* a box of at most 2 × 2 pixels: ST_CENTRES_KNOWN | the pixel centres
                            the triangle covers (bit dj·2 + di for pixel bbox[0] + di,
                            bbox[1] + dj), by the edge test; else those bits 0 (the walk tests
                            them); and every record: the edges' biases (ST_EDGE_BIAS_SHIFT) */
  st_u32 prim;           /* source triangle: its index into positions, normals, uvs, ... */
  st_i32 X[3], Y[3];     /* the snapped vertices, 8 sub-pixel bits, in the order that makes the
                            doubled area negative (edge e runs from vertex e to e + 1) */
} StSetupTri;

/* The barycentric planes of setup record r (the same index in their own array): what shading
 * reads, perspective-correct (docs/rasterization.md §5), relative to (ox, oy). */
typedef struct {
  float w0, wx, wy; /* 1/w */
  float u0, ux, uy; /* u/w (source-triangle barycentric) */
  float v0, vx, vy; /* v/w */
} StTriPlanes;

/* One step of the bsp method's fragment classification (host/bsp_tree.hpp, BspDecision): a
 * source triangle's part straddling a BSP node's plane. The fragment goes to the near side iff
 * its key (depth, id) is below that of the first candidate (a scene triangle kept at the node:
 * candidates[first_candidate, + candidate_count), the node's splitter first) covering its pixel,
 * else of the first with a setup record; with none, to the front iff d0 + du·u + dv·v > 0 at its
 * barycentrics (u, v). Targets are a piece, or ST_BSP_DECISION | the next decision. */
#define ST_BSP_DECISION 0x80000000u
typedef struct {
  st_u32 first_candidate, candidate_count;
  st_u32 node;        /* index of the node's eye side in the per-view array */
  st_u32 front, back; /* targets on the plane's front and back side */
  float d0, du, dv;   /* the plane's signed distance over the source's barycentrics */
} StBspDecision;

/* Per-pass setup options: plain passes leave them zero. A reflected pass (planar mirror) clips
 * the original geometry by the mirror plane, flips the winding and leaves the reflector out. */
typedef struct {
  float clip_x, clip_y, clip_z, clip_w; /* extra clip plane in clip space: keep plane · c >= 0 */
  st_u32 user_clip;
  st_u32 flip_winding;
  st_u32 skip_first, skip_count; /* source triangles left out of the pass */
  st_u32 keep_first, keep_count; /* with keep_count > 0, only these source triangles (a mirror's
                                    coverage pass) */
  st_i32 sample_margin;          /* sub-pixels the bounding boxes reach past the pixel centres:
                                    128 (half a pixel) for the multisample raster, which tests
                                    sample positions up to 8/16 pixel off the centre; else 0 */
} StSetupParams;

/* Material as the kernels see it: straight linear colour. */
#define ST_MODEL_UNLIT 0u
#define ST_MODEL_PHONG 1u
typedef struct {
  float r, g, b, a;
  float ambient, diffuse, specular, shininess;
  float reflectivity;
  st_u32 model;
  st_u32 texture;     /* an index into the StTexture array, or ST_NONE */
  float alpha_cutoff; /* < 0: blend; else alpha test (Material::alpha_cutoff) */
  float tr, tg, tb;   /* Material::transmittance: a fragment passes (1 − α)·(tr, tg, tb) of what is
                         behind it, per channel; read only by the tint variant (ST_TINT) */
  st_u32 pad0;
  float roughness;    /* glossy reflection: 0 a mirror (Material::roughness) */
  float f0_r, f0_g, f0_b; /* Schlick F0; f0_r < 0: none, the reflected weight is reflectivity */
} StMaterial;

/* Textures (kernels/texture_sample.inc.cl, docs/textures.md): every level of every texture is in
 * one pool of texels in linear light, 16-bit unsigned normalized RGBA (two 32-bit words: r | g << 16,
 * b | a << 16), row-major, row 0 the top row. Level l is w × h = max(width >> l, 1) ×
 * max(height >> l, 1) texels, stored from texel offset[l] as (w + 2) × (h + 2) with a border: a
 * texel each side holding what the side's wrap reads past that edge (the texel across it for
 * repeat, the edge texel for clamp and mirror). Texel (x, y) is at offset[l] + (y + 1)·(w + 2) +
 * x + 1, so a bilinear sample's two texels of a row are adjacent (texture_sample.inc.cl). */
#define ST_MAX_TEXTURE_LEVELS 15 /* 16384 = 2^14: levels 0 .. 14 */
#define ST_TEX_WRAP_REPEAT 0u
#define ST_TEX_WRAP_CLAMP 1u
#define ST_TEX_WRAP_MIRROR 2u
#define ST_TEX_SRGB 16u /* flags: the image was sRGB-encoded (decoded on upload) */
typedef struct {
  st_i32 width, height; /* level 0 */
  st_u32 levels;        /* 1 .. ST_MAX_TEXTURE_LEVELS */
  st_u32 flags;         /* wrap_s | wrap_t << 2 | ST_TEX_SRGB */
  st_u32 offset[ST_MAX_TEXTURE_LEVELS];
  st_u32 pad0;
} StTexture;


#define ST_LIGHT_DIRECTIONAL 0u
#define ST_LIGHT_POINT 1u
typedef struct {
  float x, y, z;         /* direction the light travels (directional) or position (point) */
  float r, g, b;
  st_u32 type;
  st_u32 pad0;
} StLight;

/* raster_layer: which fragments compete for a pixel, and what happens to the winner. */
#define ST_PEEL_NONE 0u   /* every fragment (opaque, stipple) */
#define ST_PEEL_KEY 1u    /* only keys after the previous layer's (depth peeling by the key) */
#define ST_PEEL_DEPTH 2u  /* only depths after the previous layer's (classic: coplanar are lost) */

#define ST_STIPPLE_NONE 0u
#define ST_STIPPLE_CHECKER 1u  /* 2x2: 3 levels */
#define ST_STIPPLE_BAYER4 2u   /* 17 levels */
#define ST_STIPPLE_BAYER8 3u   /* 65 levels */
#define ST_STIPPLE_RANDOM 4u   /* a hash of (pixel, primitive): no shared pattern */

/* mboit's moments (raster_mboit's `set`) */
#define ST_MBOIT_POWER4 0u /* b0 and 4 power moments of the warped depth */
#define ST_MBOIT_POWER8 1u /* b0 and 8 power moments */
#define ST_MBOIT_TRIG3 2u  /* b0 and 3 trigonometric (complex) moments */

#define ST_RESOLVE_OPAQUE 0u  /* the winner's colour with alpha 1, background elsewhere */
#define ST_RESOLVE_UNDER 1u   /* the winner under-composited into (accumulator, transmittance) */

typedef struct {
  st_u32 peel;
  st_u32 stipple;
  st_u32 resolve;
  st_u32 write_keys;
  float bg_r, bg_g, bg_b, bg_a; /* premultiplied background (ST_RESOLVE_OPAQUE) */
} StLayerParams;

/* The fragment lists' composite (fragments.cl raster_composite): the order of a pixel's fragments. */
#define ST_ORDER_KEY 0u   /* the depth key: the exact A-buffer */
#define ST_ORDER_TABLE 1u /* table[2·key id + back_facing]: the painter's draw order */
#define ST_ORDER_PIECE 2u /* table[the fragment's BSP piece], then the key */

/* The exact pass (methods/abuffer.cl raster_exact) sorts at most this many triangles a tile; a
 * tile with more goes to the fragment lists. */
#define ST_TILE_SORT_MAX 256

/* kbuffer keeps at most this many fragments a pixel (256 pixels × 8 slots × 24 bytes = 48 KB of
 * private memory a tile). */
#define ST_KBUFFER_MAX 8

/* The arguments SHADE_INPUT_ARGS (tile.cl) stands for, after a per-tile kernel's first six. */
#define ST_SHADE_ARG_COUNT 14

/* Per-tile statistics written by the raster kernels (ST_TILE_STATS uints a tile). */
#define ST_TS_FRAGMENTS 0  /* covered (pixel, triangle) pairs */
#define ST_TS_MAX_COUNT 1  /* the largest per-pixel count */
#define ST_TS_COVERED 2    /* pixels with a fragment */
#define ST_TS_WON 3        /* raster_layer: pixels that got a fragment in this pass */
#define ST_TS_MAX_T 4      /* raster_layer: largest transmittance left where a fragment won (float bits) */
#define ST_TILE_STATS 5

/* Per-frame constants of the shading stage. */
#define ST_ENV_NONE 0xFFFFFFFFu /* no environment map (else ST_ENV_LATLONG, _CUBE, _SPHERE of envmap.cl) */
/* The shading's env_kind is the kind, with ST_ENV_BOX set for a box-projected (parallax-
 * corrected) lookup: the device buffer then holds, after the texels (env_texel_floats), the box
 * record min, max, capture point as three float4 (w unused). */
#define ST_ENV_KIND_MASK 0xFFu
#define ST_ENV_BOX 0x100u
/* With ST_ENV_GLOSSY the buffer also holds, after the texels and any box record, the glossy
 * block (host/environment_map.hpp prefilter_block): a header of uint words — the level count L
 * (the map itself is level 0, roughness 0), the split-sum table's side n (n × n float2 over n·v
 * and roughness, nodes at i/(n − 1)), the table's offset, then per level 1 .. L − 1 its offset, width
 * and height — then the GGX-prefiltered levels (level j: roughness j/(L − 1), env_sample's layout)
 * and the table. Offsets count floats from the block's start. */
#define ST_ENV_GLOSSY 0x200u
#define ST_GLOSSY_HEADER(levels) (3u + 3u * ((levels) - 1u))
typedef struct {
  float eye_x, eye_y, eye_z;
  st_u32 light_count;
  st_u32 env_kind;
  st_i32 env_width, env_height;
  float env_intensity;
  st_i32 image_width, image_height; /* the view's image: where mirror reflections are read */
  float shade_dx, shade_dy;         /* shading happens this far (pixels) from the point rasterized:
                                       a sample's frame under multisample shading shades at the
                                       pixel's centre (−s/16 of sample s), else 0 */
} StShadeParams;

/* Planar mirrors in a view's shading: per source triangle its mirror's index (ST_NONE for none);
 * per mirror the weight k its reflection has in this view (0: none, the mirror shows its own
 * colour) and, for k > 0, its reflection image R (premultiplied RGBA, mirror-major: mirror m's
 * pixel p at m·width·height + p). A mirror fragment's straight colour becomes
 * k·R.rgb + (1 − k)·its own, its alpha stays its own: docs/reflections.md. */

#endif /* STRATA_SHARED_H */
