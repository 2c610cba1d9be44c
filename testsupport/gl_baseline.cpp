// OpenGL-on-CPU baseline (Mesa llvmpipe via EGL surfaceless). See gl_baseline.hpp.
//
// No GL loader library: every GL entry point is fetched with eglGetProcAddress (Mesa implements
// EGL_KHR_get_all_proc_addresses, so core functions are returned too) and typed with the
// PFNGL...PROC declarations of GL/glcorearb.h (Debian: libgl-dev). Only libEGL is linked for symbols.
#include "gl_baseline.hpp"

#include <EGL/egl.h>
#include <EGL/eglext.h>
#include <GL/glcorearb.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <limits>
#include <mutex>
#include <stdexcept>
#include <utility>

namespace strata::gl {
namespace {

// ---- error names ------------------------------------------------------------------------------
std::string hex(unsigned v) {
  char b[16];
  std::snprintf(b, sizeof b, "0x%04X", v);
  return b;
}

std::string egl_error_name(EGLint e) {
  switch (e) {
  case EGL_SUCCESS: return "EGL_SUCCESS";
  case EGL_NOT_INITIALIZED: return "EGL_NOT_INITIALIZED";
  case EGL_BAD_ACCESS: return "EGL_BAD_ACCESS";
  case EGL_BAD_ALLOC: return "EGL_BAD_ALLOC";
  case EGL_BAD_ATTRIBUTE: return "EGL_BAD_ATTRIBUTE";
  case EGL_BAD_CONFIG: return "EGL_BAD_CONFIG";
  case EGL_BAD_CONTEXT: return "EGL_BAD_CONTEXT";
  case EGL_BAD_CURRENT_SURFACE: return "EGL_BAD_CURRENT_SURFACE";
  case EGL_BAD_DISPLAY: return "EGL_BAD_DISPLAY";
  case EGL_BAD_MATCH: return "EGL_BAD_MATCH";
  case EGL_BAD_NATIVE_PIXMAP: return "EGL_BAD_NATIVE_PIXMAP";
  case EGL_BAD_NATIVE_WINDOW: return "EGL_BAD_NATIVE_WINDOW";
  case EGL_BAD_PARAMETER: return "EGL_BAD_PARAMETER";
  case EGL_BAD_SURFACE: return "EGL_BAD_SURFACE";
  case EGL_CONTEXT_LOST: return "EGL_CONTEXT_LOST";
  default: return "EGL error " + hex(static_cast<unsigned>(e));
  }
}

std::string gl_error_name(GLenum e) {
  switch (e) {
  case GL_NO_ERROR: return "GL_NO_ERROR";
  case GL_INVALID_ENUM: return "GL_INVALID_ENUM";
  case GL_INVALID_VALUE: return "GL_INVALID_VALUE";
  case GL_INVALID_OPERATION: return "GL_INVALID_OPERATION";
  case GL_INVALID_FRAMEBUFFER_OPERATION: return "GL_INVALID_FRAMEBUFFER_OPERATION";
  case GL_OUT_OF_MEMORY: return "GL_OUT_OF_MEMORY";
  case GL_STACK_UNDERFLOW: return "GL_STACK_UNDERFLOW";
  case GL_STACK_OVERFLOW: return "GL_STACK_OVERFLOW";
  default: return "GL error " + hex(e);
  }
}

std::string fbo_status_name(GLenum s) {
  switch (s) {
  case GL_FRAMEBUFFER_COMPLETE: return "GL_FRAMEBUFFER_COMPLETE";
  case GL_FRAMEBUFFER_UNDEFINED: return "GL_FRAMEBUFFER_UNDEFINED";
  case GL_FRAMEBUFFER_INCOMPLETE_ATTACHMENT: return "GL_FRAMEBUFFER_INCOMPLETE_ATTACHMENT";
  case GL_FRAMEBUFFER_INCOMPLETE_MISSING_ATTACHMENT:
    return "GL_FRAMEBUFFER_INCOMPLETE_MISSING_ATTACHMENT";
  case GL_FRAMEBUFFER_INCOMPLETE_DRAW_BUFFER: return "GL_FRAMEBUFFER_INCOMPLETE_DRAW_BUFFER";
  case GL_FRAMEBUFFER_INCOMPLETE_READ_BUFFER: return "GL_FRAMEBUFFER_INCOMPLETE_READ_BUFFER";
  case GL_FRAMEBUFFER_UNSUPPORTED: return "GL_FRAMEBUFFER_UNSUPPORTED";
  case GL_FRAMEBUFFER_INCOMPLETE_MULTISAMPLE: return "GL_FRAMEBUFFER_INCOMPLETE_MULTISAMPLE";
  default: return "status " + hex(s);
  }
}

[[noreturn]] void egl_fail(const char* call, const std::string& extra = {}) {
  std::string m = std::string("strata::gl: ") + call + " failed: " + egl_error_name(eglGetError());
  if (!extra.empty()) m += " (" + extra + ")";
  throw std::runtime_error(m);
}

bool has_ext(const char* list, const char* name) {
  if (!list) return false;
  const std::size_t n = std::strlen(name);
  for (const char* p = list; (p = std::strstr(p, name)) != nullptr; p += n) {
    const bool start = p == list || p[-1] == ' ';
    const bool end = p[n] == '\0' || p[n] == ' ';
    if (start && end) return true;
  }
  return false;
}

// ---- GL entry points, fetched with eglGetProcAddress -------------------------------------------
#define STRATA_GL_FUNCS(X)                                                                         \
  X(PFNGLGETERRORPROC, GetError)                                                                   \
  X(PFNGLGETSTRINGPROC, GetString)                                                                 \
  X(PFNGLGETINTEGERVPROC, GetIntegerv)                                                             \
  X(PFNGLVIEWPORTPROC, Viewport)                                                                   \
  X(PFNGLENABLEPROC, Enable)                                                                       \
  X(PFNGLDISABLEPROC, Disable)                                                                     \
  X(PFNGLDEPTHFUNCPROC, DepthFunc)                                                                 \
  X(PFNGLDEPTHMASKPROC, DepthMask)                                                                 \
  X(PFNGLBLENDFUNCPROC, BlendFunc)                                                                 \
  X(PFNGLCLEARBUFFERUIVPROC, ClearBufferuiv)                                                       \
  X(PFNGLCLEARBUFFERFVPROC, ClearBufferfv)                                                         \
  X(PFNGLFINISHPROC, Finish)                                                                       \
  X(PFNGLREADPIXELSPROC, ReadPixels)                                                               \
  X(PFNGLREADBUFFERPROC, ReadBuffer)                                                               \
  X(PFNGLDRAWBUFFERSPROC, DrawBuffers)                                                             \
  X(PFNGLPIXELSTOREIPROC, PixelStorei)                                                             \
  X(PFNGLGENTEXTURESPROC, GenTextures)                                                             \
  X(PFNGLDELETETEXTURESPROC, DeleteTextures)                                                       \
  X(PFNGLBINDTEXTUREPROC, BindTexture)                                                             \
  X(PFNGLACTIVETEXTUREPROC, ActiveTexture)                                                         \
  X(PFNGLTEXIMAGE2DPROC, TexImage2D)                                                               \
  X(PFNGLTEXPARAMETERIPROC, TexParameteri)                                                         \
  X(PFNGLGENFRAMEBUFFERSPROC, GenFramebuffers)                                                     \
  X(PFNGLDELETEFRAMEBUFFERSPROC, DeleteFramebuffers)                                               \
  X(PFNGLBINDFRAMEBUFFERPROC, BindFramebuffer)                                                     \
  X(PFNGLFRAMEBUFFERTEXTURE2DPROC, FramebufferTexture2D)                                           \
  X(PFNGLCHECKFRAMEBUFFERSTATUSPROC, CheckFramebufferStatus)                                       \
  X(PFNGLGENBUFFERSPROC, GenBuffers)                                                               \
  X(PFNGLDELETEBUFFERSPROC, DeleteBuffers)                                                         \
  X(PFNGLBINDBUFFERPROC, BindBuffer)                                                               \
  X(PFNGLBUFFERDATAPROC, BufferData)                                                               \
  X(PFNGLGENVERTEXARRAYSPROC, GenVertexArrays)                                                     \
  X(PFNGLDELETEVERTEXARRAYSPROC, DeleteVertexArrays)                                               \
  X(PFNGLBINDVERTEXARRAYPROC, BindVertexArray)                                                     \
  X(PFNGLVERTEXATTRIBPOINTERPROC, VertexAttribPointer)                                             \
  X(PFNGLENABLEVERTEXATTRIBARRAYPROC, EnableVertexAttribArray)                                     \
  X(PFNGLCREATESHADERPROC, CreateShader)                                                           \
  X(PFNGLSHADERSOURCEPROC, ShaderSource)                                                           \
  X(PFNGLCOMPILESHADERPROC, CompileShader)                                                         \
  X(PFNGLGETSHADERIVPROC, GetShaderiv)                                                             \
  X(PFNGLGETSHADERINFOLOGPROC, GetShaderInfoLog)                                                   \
  X(PFNGLDELETESHADERPROC, DeleteShader)                                                           \
  X(PFNGLCREATEPROGRAMPROC, CreateProgram)                                                         \
  X(PFNGLATTACHSHADERPROC, AttachShader)                                                           \
  X(PFNGLLINKPROGRAMPROC, LinkProgram)                                                             \
  X(PFNGLGETPROGRAMIVPROC, GetProgramiv)                                                           \
  X(PFNGLGETPROGRAMINFOLOGPROC, GetProgramInfoLog)                                                 \
  X(PFNGLDELETEPROGRAMPROC, DeleteProgram)                                                         \
  X(PFNGLUSEPROGRAMPROC, UseProgram)                                                               \
  X(PFNGLGETUNIFORMLOCATIONPROC, GetUniformLocation)                                               \
  X(PFNGLUNIFORMMATRIX4FVPROC, UniformMatrix4fv)                                                   \
  X(PFNGLUNIFORM1IPROC, Uniform1i)                                                                 \
  X(PFNGLDRAWARRAYSPROC, DrawArrays)                                                               \
  X(PFNGLGENQUERIESPROC, GenQueries)                                                               \
  X(PFNGLDELETEQUERIESPROC, DeleteQueries)                                                         \
  X(PFNGLBEGINQUERYPROC, BeginQuery)                                                               \
  X(PFNGLENDQUERYPROC, EndQuery)                                                                   \
  X(PFNGLGETQUERYOBJECTUIVPROC, GetQueryObjectuiv)

// GL 4.x entry points, loaded when the 4.3 context is made (has_gl43).
#define STRATA_GL43_FUNCS(X)                                                                       \
  X(PFNGLBINDIMAGETEXTUREPROC, BindImageTexture)                                                   \
  X(PFNGLBINDBUFFERBASEPROC, BindBufferBase)                                                       \
  X(PFNGLMEMORYBARRIERPROC, MemoryBarrier)                                                         \
  X(PFNGLCLEARTEXIMAGEPROC, ClearTexImage)                                                         \
  X(PFNGLBUFFERSUBDATAPROC, BufferSubData)                                                         \
  X(PFNGLGETBUFFERSUBDATAPROC, GetBufferSubData)                                                   \
  X(PFNGLBLENDFUNCIPROC, BlendFunci)                                                               \
  X(PFNGLUNIFORM1FPROC, Uniform1f)                                                                 \
  X(PFNGLUNIFORM1UIPROC, Uniform1ui)                                                               \
  X(PFNGLUNIFORM4FVPROC, Uniform4fv)                                                               \
  X(PFNGLCOLORMASKPROC, ColorMask)                                                                 \
  X(PFNGLGETTEXIMAGEPROC, GetTexImage)

// One GL entry point through EGL, or an error naming it.
template <typename F>
void load_gl(F& fn, const char* name) {
  fn = reinterpret_cast<F>(eglGetProcAddress(name));
  if (!fn) throw std::runtime_error(std::string("strata::gl: eglGetProcAddress(\"") + name + "\") returned NULL");
}

#define STRATA_GL_DECL(type, name) type name = nullptr;
#define STRATA_GL_LOAD(type, name) load_gl(name, "gl" #name);

struct Gl43Funcs {
  STRATA_GL43_FUNCS(STRATA_GL_DECL)
  void load() { STRATA_GL43_FUNCS(STRATA_GL_LOAD) }
};

struct GlFuncs {
  STRATA_GL_FUNCS(STRATA_GL_DECL)
  void load() { STRATA_GL_FUNCS(STRATA_GL_LOAD) }
};

#undef STRATA_GL_DECL
#undef STRATA_GL_LOAD

// EGLDisplay handles are process-wide (the surfaceless display is one per process), so terminate
// only when the last Baseline using it goes away.
std::mutex g_display_mutex;
int g_display_refs = 0;

constexpr uint32_t kEmpty = 0xFFFFFFFFu;

// ---- shaders (GLSL 3.30 core) -----------------------------------------------------------------
const char* const kIdVs = R"(#version 330 core
layout(location = 0) in vec3 a_pos;
uniform mat4 u_mvp;
void main() { gl_Position = u_mvp * vec4(a_pos, 1.0); }
)";
const char* const kIdFs = R"(#version 330 core
layout(location = 0) out uint o_id;
void main() { o_id = uint(gl_PrimitiveID) + 1u; }
)";

const char* const kShadeVs = R"(#version 330 core
layout(location = 0) in vec3 a_pos;
layout(location = 1) in vec4 a_col;
uniform mat4 u_mvp;
out vec4 v_col;
void main() { v_col = a_col; gl_Position = u_mvp * vec4(a_pos, 1.0); }
)";
const char* const kShadeFs = R"(#version 330 core
in vec4 v_col;
layout(location = 0) out vec4 o_col;
void main() { o_col = v_col; }
)";

const char* const kPeelVs = R"(#version 330 core
layout(location = 0) in vec3 a_pos;
layout(location = 1) in vec4 a_col;
uniform mat4 u_mvp;
flat out vec4 v_col;
void main() { v_col = a_col; gl_Position = u_mvp * vec4(a_pos, 1.0); }
)";
// Classic depth-only peel: discard what is not strictly behind the previous layer.
const char* const kPeelFs = R"(#version 330 core
flat in vec4 v_col;
uniform sampler2D u_prev_depth;
uniform int u_first;
layout(location = 0) out vec4 o_col;
void main() {
  if (u_first == 0) {
    float prev = texelFetch(u_prev_depth, ivec2(gl_FragCoord.xy), 0).r;
    if (gl_FragCoord.z <= prev) discard;
  }
  o_col = vec4(v_col.rgb * v_col.a, v_col.a);  // premultiplied
}
)";

// Full-screen triangle; the layer is blended UNDER the accumulator with
// glBlendFunc(GL_ONE_MINUS_DST_ALPHA, GL_ONE): C += (1-A)*c_premul, A += (1-A)*a.
const char* const kCompVs = R"(#version 330 core
void main() {
  vec2 p = vec2(float((gl_VertexID << 1) & 2), float(gl_VertexID & 2));
  gl_Position = vec4(p * 2.0 - 1.0, 0.0, 1.0);
}
)";
const char* const kCompFs = R"(#version 330 core
uniform sampler2D u_layer;
layout(location = 0) out vec4 o_col;
void main() { o_col = texelFetch(u_layer, ivec2(gl_FragCoord.xy), 0); }
)";

// ---- shaders of the GL 4.3 context (GLSL 4.30 core) --------------------------------------------
// The 4.3 programs reuse the 3.3 vertex shaders kPeelVs (flat per-triangle colour) and kCompVs
// (the full-screen triangle): shaders of different core versions link together.
// Linked list, geometry pass. u_count_only: the sizing pass (per-pixel counts in u_heads).
const char* const kListAppendFs = R"(#version 430 core
flat in vec4 v_col;
layout(r32ui, binding = 0) uniform coherent uimage2D u_heads;
layout(binding = 0, offset = 0) uniform atomic_uint u_count;
struct Node { vec4 color; float depth; uint next; uint prim; uint pad; };
layout(std430, binding = 1) buffer Nodes { Node nodes[]; };
uniform uint u_count_only;
void main() {
  ivec2 p = ivec2(gl_FragCoord.xy);
  if (u_count_only != 0u) {
    imageAtomicAdd(u_heads, p, 1u);
    atomicCounterIncrement(u_count);
    return;
  }
  uint i = atomicCounterIncrement(u_count);
  if (i >= uint(nodes.length())) return;
  uint prev = imageAtomicExchange(u_heads, p, i);
  nodes[i].color = v_col;
  nodes[i].depth = gl_FragCoord.z;
  nodes[i].next = prev;
  nodes[i].prim = uint(gl_PrimitiveID);
}
)";
// Linked list, resolve pass; MAX_FRAGS is defined before this text (the longest list).
const char* const kListResolveFs = R"(
layout(r32ui, binding = 0) uniform readonly uimage2D u_heads;
layout(r32ui, binding = 1) uniform writeonly uimage2D u_tie;
struct Node { vec4 color; float depth; uint next; uint prim; uint pad; };
layout(std430, binding = 1) readonly buffer Nodes { Node nodes[]; };
uniform vec4 u_background;
uniform uint u_ties;
layout(location = 0) out vec4 o_col;
void main() {
  ivec2 p = ivec2(gl_FragCoord.xy);
  float depth[MAX_FRAGS];
  uint prim[MAX_FRAGS], idx[MAX_FRAGS];
  int n = 0;
  for (uint i = imageLoad(u_heads, p).r; i != 0xFFFFFFFFu && n < MAX_FRAGS; i = nodes[i].next) {
    float d = nodes[i].depth;
    uint q = nodes[i].prim;
    int k = n++;
    for (; k > 0 && (depth[k - 1] > d || (depth[k - 1] == d && prim[k - 1] > q)); --k) {
      depth[k] = depth[k - 1];
      prim[k] = prim[k - 1];
      idx[k] = idx[k - 1];
    }
    depth[k] = d;
    prim[k] = q;
    idx[k] = i;
  }
  vec4 c = vec4(0.0);
  float T = 1.0;
  uint tie = 0u;
  for (int k = 0; k < n; ++k) {
    vec4 f = nodes[idx[k]].color;
    float wa = T * f.a;
    c += vec4(wa * f.rgb, wa);
    T *= 1.0 - f.a;
    if (k > 0 && depth[k] == depth[k - 1]) tie = 1u;
  }
  o_col = c + T * u_background;
  if (u_ties != 0u) imageStore(u_tie, p, uvec4(tie));
}
)";
// WBOIT, geometry pass: wboit.cl's weight (equation 7 of McGuire & Bavoil 2013).
const char* const kWboitFs = R"(#version 430 core
flat in vec4 v_col;
uniform float u_near;
uniform float u_far;
layout(location = 0) out vec4 o_accum;
layout(location = 1) out vec4 o_reveal;
void main() {
  float a = v_col.a;
  float zndc = 2.0 * gl_FragCoord.z - 1.0;
  float d = (2.0 * u_near * u_far) / ((u_far + u_near) - zndc * (u_far - u_near));
  float d5 = d * (1.0 / 5.0), d200 = d * (1.0 / 200.0);
  float d200_3 = d200 * d200 * d200;
  float w = a * clamp(10.0 / (1e-5 + d5 * d5 + d200_3 * d200_3), 1e-2, 3e3);
  o_accum = vec4(v_col.rgb * a * w, a * w);
  o_reveal = vec4(a);
}
)";
const char* const kWboitResolveFs = R"(#version 430 core
layout(binding = 0) uniform sampler2D u_accum;
layout(binding = 1) uniform sampler2D u_reveal;
uniform vec4 u_background;
layout(location = 0) out vec4 o_col;
void main() {
  ivec2 p = ivec2(gl_FragCoord.xy);
  vec4 acc = texelFetch(u_accum, p, 0);
  float reveal = texelFetch(u_reveal, p, 0).r;
  float cover = 1.0 - reveal;
  float k = (1.0 / max(acc.a, 1e-5)) * cover;
  o_col = vec4(acc.rgb * k, cover) + reveal * u_background;
}
)";

double median(std::vector<double> v) {
  if (v.empty()) return 0.0;
  std::sort(v.begin(), v.end());
  const std::size_t n = v.size();
  return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

double now_ms() {
  using clock = std::chrono::steady_clock;
  return std::chrono::duration<double, std::milli>(clock::now().time_since_epoch()).count();
}

} // namespace

// ================================================================================================
struct Baseline::Impl {
  EGLDisplay dpy = EGL_NO_DISPLAY;
  EGLContext ctx = EGL_NO_CONTEXT;
  bool display_ref = false;
  GlFuncs g;
  std::string renderer, version, vendor;
  GLint max_tex = 0;

  GLuint prog_id = 0, prog_shade = 0, prog_peel = 0, prog_comp = 0;
  GLint id_mvp = -1, shade_mvp = -1, peel_mvp = -1, peel_prev = -1, peel_first = -1, comp_layer = -1;
  GLuint empty_vao = 0;

  // the GL 4.3 core context (has_gl43), on the same display
  EGLConfig config = nullptr;
  EGLContext ctx43 = EGL_NO_CONTEXT;
  bool tried43 = false;
  std::string why43;
  Gl43Funcs g4;
  GLuint prog_append = 0, prog_wboit = 0, prog_wboit_resolve = 0, empty_vao43 = 0;
  GLint append_mvp = -1, append_count_only = -1, wboit_mvp = -1, wboit_near = -1, wboit_far = -1,
        wboit_bg = -1;

  ~Impl() { release(); }

  // --- error checking ---
  void check(const char* call) const {
    const GLenum e = g.GetError();
    if (e == GL_NO_ERROR) return;
    std::string m = std::string("strata::gl: ") + call + " failed: " + gl_error_name(e);
    // drain any further queued errors so the next check starts clean
    for (int i = 0; i < 16 && g.GetError() != GL_NO_ERROR; ++i) {
    }
    throw std::runtime_error(m);
  }

  void make_current() const {
    if (eglGetCurrentContext() == ctx) return;
    if (!eglMakeCurrent(dpy, EGL_NO_SURFACE, EGL_NO_SURFACE, ctx)) egl_fail("eglMakeCurrent");
  }

  // Creates (once) and makes current the GL 4.3 core context; false with why43 when impossible.
  bool make_current43() {
    if (!tried43) {
      tried43 = true;
      const EGLint attr[] = {EGL_CONTEXT_MAJOR_VERSION_KHR, 4, EGL_CONTEXT_MINOR_VERSION_KHR, 3,
                             EGL_CONTEXT_OPENGL_PROFILE_MASK_KHR,
                             EGL_CONTEXT_OPENGL_CORE_PROFILE_BIT_KHR, EGL_NONE};
      ctx43 = eglCreateContext(dpy, config, EGL_NO_CONTEXT, attr);
      if (ctx43 == EGL_NO_CONTEXT) {
        why43 = "eglCreateContext(OpenGL 4.3 core) failed: " + egl_error_name(eglGetError());
        return false;
      }
      try {
        if (!eglMakeCurrent(dpy, EGL_NO_SURFACE, EGL_NO_SURFACE, ctx43))
          egl_fail("eglMakeCurrent(OpenGL 4.3 core)");
        g4.load();
        while (g.GetError() != GL_NO_ERROR) {
        }
        prog_append = program(kPeelVs, kListAppendFs, "linked_list append");
        append_mvp = uniform(prog_append, "u_mvp");
        append_count_only = uniform(prog_append, "u_count_only");
        prog_wboit = program(kPeelVs, kWboitFs, "wboit accumulate");
        wboit_mvp = uniform(prog_wboit, "u_mvp");
        wboit_near = uniform(prog_wboit, "u_near");
        wboit_far = uniform(prog_wboit, "u_far");
        prog_wboit_resolve = program(kCompVs, kWboitResolveFs, "wboit resolve");
        wboit_bg = uniform(prog_wboit_resolve, "u_background");
        g.GenVertexArrays(1, &empty_vao43);
        check("glGenVertexArrays");
      } catch (const std::exception& e) {
        why43 = e.what();
        eglMakeCurrent(dpy, EGL_NO_SURFACE, EGL_NO_SURFACE, EGL_NO_CONTEXT);
        eglDestroyContext(dpy, ctx43);
        ctx43 = EGL_NO_CONTEXT;
        return false;
      }
    }
    if (ctx43 == EGL_NO_CONTEXT) return false;
    if (eglGetCurrentContext() != ctx43 &&
        !eglMakeCurrent(dpy, EGL_NO_SURFACE, EGL_NO_SURFACE, ctx43))
      egl_fail("eglMakeCurrent(OpenGL 4.3 core)");
    return true;
  }

  void release() noexcept {
    if (ctx43 != EGL_NO_CONTEXT) {  // its programs and objects go with it
      eglMakeCurrent(dpy, EGL_NO_SURFACE, EGL_NO_SURFACE, EGL_NO_CONTEXT);
      eglDestroyContext(dpy, ctx43);
      ctx43 = EGL_NO_CONTEXT;
    }
    if (ctx != EGL_NO_CONTEXT) {
      if (eglGetCurrentContext() == ctx ||
          eglMakeCurrent(dpy, EGL_NO_SURFACE, EGL_NO_SURFACE, ctx)) {
        if (g.DeleteProgram) {
          for (GLuint p : {prog_id, prog_shade, prog_peel, prog_comp})
            if (p) g.DeleteProgram(p);
        }
        if (g.DeleteVertexArrays && empty_vao) g.DeleteVertexArrays(1, &empty_vao);
        if (g.GetError)
          while (g.GetError() != GL_NO_ERROR) {
          }
      }
      eglMakeCurrent(dpy, EGL_NO_SURFACE, EGL_NO_SURFACE, EGL_NO_CONTEXT);
      eglDestroyContext(dpy, ctx);
      ctx = EGL_NO_CONTEXT;
    }
    if (display_ref) {
      std::lock_guard<std::mutex> lock(g_display_mutex);
      if (--g_display_refs == 0) eglTerminate(dpy);
      display_ref = false;
    }
    dpy = EGL_NO_DISPLAY;
  }

  // --- setup ---
  void init() {
    // Force the software rasterizer without overriding an explicit user choice.
    setenv("LIBGL_ALWAYS_SOFTWARE", "1", 0);
    setenv("GALLIUM_DRIVER", "llvmpipe", 0);

    const char* client_ext = eglQueryString(EGL_NO_DISPLAY, EGL_EXTENSIONS);
    if (!client_ext) egl_fail("eglQueryString(EGL_NO_DISPLAY, EGL_EXTENSIONS)",
                              "EGL client extensions unsupported: no platform display possible");
    if (!has_ext(client_ext, "EGL_EXT_platform_base"))
      throw std::runtime_error("strata::gl: EGL client extension EGL_EXT_platform_base missing "
                               "(client extensions: " + std::string(client_ext) + ")");
    if (!has_ext(client_ext, "EGL_MESA_platform_surfaceless"))
      throw std::runtime_error("strata::gl: EGL client extension EGL_MESA_platform_surfaceless "
                               "missing; is Mesa's EGL (Debian: libegl-mesa0) installed? (client "
                               "extensions: " + std::string(client_ext) + ")");
    auto get_platform_display = reinterpret_cast<PFNEGLGETPLATFORMDISPLAYEXTPROC>(
        eglGetProcAddress("eglGetPlatformDisplayEXT"));
    if (!get_platform_display)
      throw std::runtime_error("strata::gl: eglGetProcAddress(\"eglGetPlatformDisplayEXT\") "
                               "returned NULL");
    dpy = get_platform_display(EGL_PLATFORM_SURFACELESS_MESA, EGL_DEFAULT_DISPLAY, nullptr);
    if (dpy == EGL_NO_DISPLAY) egl_fail("eglGetPlatformDisplayEXT(EGL_PLATFORM_SURFACELESS_MESA)");

    {
      std::lock_guard<std::mutex> lock(g_display_mutex);
      EGLint major = 0, minor = 0;
      if (!eglInitialize(dpy, &major, &minor))
        egl_fail("eglInitialize", "surfaceless platform; Debian: libegl-mesa0, libgl1-mesa-dri");
      ++g_display_refs;
      display_ref = true;
    }

    const char* dpy_ext = eglQueryString(dpy, EGL_EXTENSIONS);
    if (!dpy_ext) egl_fail("eglQueryString(EGL_EXTENSIONS)");
    if (!has_ext(dpy_ext, "EGL_KHR_surfaceless_context"))
      throw std::runtime_error("strata::gl: EGL_KHR_surfaceless_context missing on the "
                               "surfaceless display");
    if (!has_ext(dpy_ext, "EGL_KHR_create_context"))
      throw std::runtime_error("strata::gl: EGL_KHR_create_context missing: cannot request a core "
                               "profile context");

    if (!eglBindAPI(EGL_OPENGL_API)) egl_fail("eglBindAPI(EGL_OPENGL_API)");

    config = nullptr; // EGL_NO_CONFIG_KHR
    if (!has_ext(dpy_ext, "EGL_KHR_no_config_context")) {
      const EGLint cfg_attr[] = {EGL_RENDERABLE_TYPE, EGL_OPENGL_BIT, EGL_NONE};
      EGLint n = 0;
      if (!eglChooseConfig(dpy, cfg_attr, &config, 1, &n)) egl_fail("eglChooseConfig");
      if (n < 1)
        throw std::runtime_error("strata::gl: eglChooseConfig: no config with EGL_OPENGL_BIT");
    }

    const EGLint ctx_attr[] = {EGL_CONTEXT_MAJOR_VERSION_KHR,
                               3,
                               EGL_CONTEXT_MINOR_VERSION_KHR,
                               3,
                               EGL_CONTEXT_OPENGL_PROFILE_MASK_KHR,
                               EGL_CONTEXT_OPENGL_CORE_PROFILE_BIT_KHR,
                               EGL_NONE};
    ctx = eglCreateContext(dpy, config, EGL_NO_CONTEXT, ctx_attr);
    if (ctx == EGL_NO_CONTEXT) egl_fail("eglCreateContext(OpenGL 3.3 core)");
    if (!eglMakeCurrent(dpy, EGL_NO_SURFACE, EGL_NO_SURFACE, ctx))
      egl_fail("eglMakeCurrent(EGL_NO_SURFACE)");

    g.load();
    while (g.GetError() != GL_NO_ERROR) {
    }
    auto str = [&](GLenum name, const char* what) {
      const GLubyte* s = g.GetString(name);
      check(what);
      if (!s) throw std::runtime_error(std::string("strata::gl: ") + what + " returned NULL");
      return std::string(reinterpret_cast<const char*>(s));
    };
    renderer = str(GL_RENDERER, "glGetString(GL_RENDERER)");
    version = str(GL_VERSION, "glGetString(GL_VERSION)");
    vendor = str(GL_VENDOR, "glGetString(GL_VENDOR)");
    if (renderer.find("llvmpipe") == std::string::npos)
      throw std::runtime_error("strata::gl: GL_RENDERER is \"" + renderer +
                               "\", not llvmpipe (check GALLIUM_DRIVER / LIBGL_ALWAYS_SOFTWARE)");
    g.GetIntegerv(GL_MAX_TEXTURE_SIZE, &max_tex);
    check("glGetIntegerv(GL_MAX_TEXTURE_SIZE)");

    prog_id = program(kIdVs, kIdFs, "nearest_ids");
    id_mvp = uniform(prog_id, "u_mvp");
    prog_shade = program(kShadeVs, kShadeFs, "single_layer");
    shade_mvp = uniform(prog_shade, "u_mvp");
    prog_peel = program(kPeelVs, kPeelFs, "depth_peel");
    peel_mvp = uniform(prog_peel, "u_mvp");
    peel_prev = uniform(prog_peel, "u_prev_depth");
    peel_first = uniform(prog_peel, "u_first");
    prog_comp = program(kCompVs, kCompFs, "peel_composite");
    comp_layer = uniform(prog_comp, "u_layer");
    g.GenVertexArrays(1, &empty_vao);
    check("glGenVertexArrays");
  }

  GLuint shader(GLenum type, const char* src, const char* what) {
    const GLuint s = g.CreateShader(type);
    check("glCreateShader");
    if (!s) throw std::runtime_error("strata::gl: glCreateShader returned 0");
    g.ShaderSource(s, 1, &src, nullptr);
    check("glShaderSource");
    g.CompileShader(s);
    check("glCompileShader");
    GLint ok = GL_FALSE;
    g.GetShaderiv(s, GL_COMPILE_STATUS, &ok);
    check("glGetShaderiv(GL_COMPILE_STATUS)");
    if (!ok) {
      char log[4096] = {};
      g.GetShaderInfoLog(s, sizeof log, nullptr, log);
      g.DeleteShader(s);
      throw std::runtime_error(std::string("strata::gl: glCompileShader(") + what +
                               (type == GL_VERTEX_SHADER ? " vertex" : " fragment") +
                               ") failed: " + log);
    }
    return s;
  }

  GLuint program(const char* vs_src, const char* fs_src, const char* what) {
    const GLuint vs = shader(GL_VERTEX_SHADER, vs_src, what);
    const GLuint fs = shader(GL_FRAGMENT_SHADER, fs_src, what);
    const GLuint p = g.CreateProgram();
    check("glCreateProgram");
    g.AttachShader(p, vs);
    check("glAttachShader");
    g.AttachShader(p, fs);
    check("glAttachShader");
    g.LinkProgram(p);
    check("glLinkProgram");
    g.DeleteShader(vs);
    g.DeleteShader(fs);
    check("glDeleteShader");
    GLint ok = GL_FALSE;
    g.GetProgramiv(p, GL_LINK_STATUS, &ok);
    check("glGetProgramiv(GL_LINK_STATUS)");
    if (!ok) {
      char log[4096] = {};
      g.GetProgramInfoLog(p, sizeof log, nullptr, log);
      g.DeleteProgram(p);
      throw std::runtime_error(std::string("strata::gl: glLinkProgram(") + what +
                               ") failed: " + log);
    }
    return p;
  }

  GLint uniform(GLuint p, const char* name) {
    const GLint loc = g.GetUniformLocation(p, name);
    check("glGetUniformLocation");
    if (loc < 0)
      throw std::runtime_error(std::string("strata::gl: glGetUniformLocation(\"") + name +
                               "\") returned -1");
    return loc;
  }

  // --- per-call resources, deleted at scope exit (context is current for the call) ---
  struct Scratch {
    const Impl* impl;
    std::vector<GLuint> tex, fbo, buf, vao, query;
    explicit Scratch(const Impl* i) : impl(i) {}
    Scratch(const Scratch&) = delete;
    Scratch& operator=(const Scratch&) = delete;
    ~Scratch() {
      const GlFuncs& f = impl->g;
      f.BindFramebuffer(GL_FRAMEBUFFER, 0);
      f.BindVertexArray(0);
      f.UseProgram(0);
      if (!tex.empty()) f.DeleteTextures(static_cast<GLsizei>(tex.size()), tex.data());
      if (!fbo.empty()) f.DeleteFramebuffers(static_cast<GLsizei>(fbo.size()), fbo.data());
      if (!buf.empty()) f.DeleteBuffers(static_cast<GLsizei>(buf.size()), buf.data());
      if (!vao.empty()) f.DeleteVertexArrays(static_cast<GLsizei>(vao.size()), vao.data());
      if (!query.empty()) f.DeleteQueries(static_cast<GLsizei>(query.size()), query.data());
      while (f.GetError() != GL_NO_ERROR) {
      }
    }
  };

  GLuint texture(Scratch& s, GLint internal, GLenum format, GLenum type, int w, int h,
                 const char* what) {
    GLuint t = 0;
    g.GenTextures(1, &t);
    check("glGenTextures");
    s.tex.push_back(t);
    g.BindTexture(GL_TEXTURE_2D, t);
    check("glBindTexture");
    g.TexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MIN_FILTER, GL_NEAREST);
    g.TexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MAG_FILTER, GL_NEAREST);
    g.TexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_S, GL_CLAMP_TO_EDGE);
    g.TexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_T, GL_CLAMP_TO_EDGE);
    g.TexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MAX_LEVEL, 0);
    check("glTexParameteri");
    g.TexImage2D(GL_TEXTURE_2D, 0, internal, w, h, 0, format, type, nullptr);
    const std::string call = std::string("glTexImage2D(") + what + ")";
    check(call.c_str());
    g.BindTexture(GL_TEXTURE_2D, 0);
    return t;
  }

  GLuint framebuffer(Scratch& s, GLuint color, GLuint depth, const char* what) {
    GLuint f = 0;
    g.GenFramebuffers(1, &f);
    check("glGenFramebuffers");
    s.fbo.push_back(f);
    g.BindFramebuffer(GL_FRAMEBUFFER, f);
    check("glBindFramebuffer");
    g.FramebufferTexture2D(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT0, GL_TEXTURE_2D, color, 0);
    check("glFramebufferTexture2D(GL_COLOR_ATTACHMENT0)");
    if (depth) {
      g.FramebufferTexture2D(GL_FRAMEBUFFER, GL_DEPTH_ATTACHMENT, GL_TEXTURE_2D, depth, 0);
      check("glFramebufferTexture2D(GL_DEPTH_ATTACHMENT)");
    }
    const GLenum draw = GL_COLOR_ATTACHMENT0;
    g.DrawBuffers(1, &draw);
    check("glDrawBuffers");
    g.ReadBuffer(GL_COLOR_ATTACHMENT0);
    check("glReadBuffer");
    const GLenum st = g.CheckFramebufferStatus(GL_FRAMEBUFFER);
    check("glCheckFramebufferStatus");
    if (st != GL_FRAMEBUFFER_COMPLETE)
      throw std::runtime_error(std::string("strata::gl: framebuffer (") + what +
                               ") incomplete: glCheckFramebufferStatus = " + fbo_status_name(st));
    return f;
  }

  // VAO with positions at location 0 and (optionally) a float4 colour per vertex at location 1.
  GLuint mesh(Scratch& s, const std::vector<float>& positions, const std::vector<float>* colors) {
    GLuint v = 0;
    g.GenVertexArrays(1, &v);
    check("glGenVertexArrays");
    s.vao.push_back(v);
    g.BindVertexArray(v);
    check("glBindVertexArray");
    auto upload = [&](const std::vector<float>& data, GLuint loc, GLint comps) {
      GLuint b = 0;
      g.GenBuffers(1, &b);
      check("glGenBuffers");
      s.buf.push_back(b);
      g.BindBuffer(GL_ARRAY_BUFFER, b);
      check("glBindBuffer(GL_ARRAY_BUFFER)");
      g.BufferData(GL_ARRAY_BUFFER, static_cast<GLsizeiptr>(data.size() * sizeof(float)),
                   data.data(), GL_STATIC_DRAW);
      check("glBufferData(GL_ARRAY_BUFFER)");
      g.VertexAttribPointer(loc, comps, GL_FLOAT, GL_FALSE, 0, nullptr);
      check("glVertexAttribPointer");
      g.EnableVertexAttribArray(loc);
      check("glEnableVertexAttribArray");
    };
    upload(positions, 0, 3);
    if (colors) upload(*colors, 1, 4);
    return v;
  }

  void validate(const std::vector<float>& positions, const float* mvp, int w, int h) const {
    if (!mvp) throw std::invalid_argument("strata::gl: mvp is null");
    if (w <= 0 || h <= 0 || w > max_tex || h > max_tex)
      throw std::invalid_argument("strata::gl: image size " + std::to_string(w) + "x" +
                                  std::to_string(h) + " outside 1.." + std::to_string(max_tex));
    if (positions.size() % 9 != 0)
      throw std::invalid_argument("strata::gl: positions.size() = " +
                                  std::to_string(positions.size()) +
                                  " is not a multiple of 9 (3 xyz vertices per triangle)");
    if (positions.size() / 3 > static_cast<std::size_t>(std::numeric_limits<GLsizei>::max()))
      throw std::invalid_argument("strata::gl: too many vertices");
  }

  void common_state(int w, int h) {
    g.Viewport(0, 0, w, h);
    check("glViewport");
    g.Disable(GL_CULL_FACE);
    g.Disable(GL_BLEND);
    g.Disable(GL_SCISSOR_TEST);
    g.Disable(GL_DITHER);
    check("glDisable");
    g.Enable(GL_DEPTH_TEST);
    check("glEnable(GL_DEPTH_TEST)");
    g.DepthFunc(GL_LESS);
    check("glDepthFunc(GL_LESS)");
    g.DepthMask(GL_TRUE);
    check("glDepthMask");
  }

  void finish() {
    g.Finish();
    check("glFinish");
  }
};

// ================================================================================================
Baseline::Baseline(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
Baseline::Baseline(Baseline&&) noexcept = default;
Baseline& Baseline::operator=(Baseline&&) noexcept = default;
Baseline::~Baseline() = default;

std::optional<Baseline> Baseline::create(std::string* why_not) {
  try {
    auto impl = std::make_unique<Impl>();
    impl->init();
    return Baseline(std::move(impl));
  } catch (const std::exception& e) {
    if (why_not) *why_not = e.what();
    return std::nullopt;
  }
}

const std::string& Baseline::renderer() const { return impl_->renderer; }
const std::string& Baseline::version() const { return impl_->version; }
const std::string& Baseline::vendor() const { return impl_->vendor; }

std::vector<uint32_t> Baseline::nearest_ids(const std::vector<float>& positions,
                                            const float mvp[16], int w, int h) {
  Impl& m = *impl_;
  m.validate(positions, mvp, w, h);
  m.make_current();
  const GlFuncs& g = m.g;
  Impl::Scratch s(&m);

  const GLuint color = m.texture(s, GL_R32UI, GL_RED_INTEGER, GL_UNSIGNED_INT, w, h, "GL_R32UI");
  const GLuint depth =
      m.texture(s, GL_DEPTH_COMPONENT32F, GL_DEPTH_COMPONENT, GL_FLOAT, w, h, "DEPTH_COMPONENT32F");
  m.framebuffer(s, color, depth, "R32UI + DEPTH_COMPONENT32F");
  const GLuint vao = m.mesh(s, positions, nullptr);

  m.common_state(w, h);
  const GLuint zero[4] = {0, 0, 0, 0};
  g.ClearBufferuiv(GL_COLOR, 0, zero);
  m.check("glClearBufferuiv(GL_COLOR)");
  const GLfloat one = 1.0f;
  g.ClearBufferfv(GL_DEPTH, 0, &one);
  m.check("glClearBufferfv(GL_DEPTH)");
  g.UseProgram(m.prog_id);
  m.check("glUseProgram");
  g.UniformMatrix4fv(m.id_mvp, 1, GL_FALSE, mvp);
  m.check("glUniformMatrix4fv");
  g.BindVertexArray(vao);
  m.check("glBindVertexArray");
  g.DrawArrays(GL_TRIANGLES, 0, static_cast<GLsizei>(positions.size() / 3));
  m.check("glDrawArrays(GL_TRIANGLES)");

  std::vector<uint32_t> gl_rows(static_cast<std::size_t>(w) * static_cast<std::size_t>(h));
  g.PixelStorei(GL_PACK_ALIGNMENT, 4);
  m.check("glPixelStorei");
  g.ReadPixels(0, 0, w, h, GL_RED_INTEGER, GL_UNSIGNED_INT, gl_rows.data());
  m.check("glReadPixels(GL_RED_INTEGER, GL_UNSIGNED_INT)");

  std::vector<uint32_t> out(gl_rows.size());
  const std::size_t W = static_cast<std::size_t>(w);
  for (std::size_t y = 0; y < static_cast<std::size_t>(h); ++y) {
    const uint32_t* src = gl_rows.data() + (static_cast<std::size_t>(h) - 1 - y) * W;
    uint32_t* dst = out.data() + y * W;
    for (std::size_t x = 0; x < W; ++x) dst[x] = src[x] == 0 ? kEmpty : src[x] - 1;
  }
  return out;
}

double Baseline::time_single_layer(const std::vector<float>& positions, const float mvp[16], int w,
                                   int h, int repeats, std::vector<double>* ms_each) {
  Impl& m = *impl_;
  m.validate(positions, mvp, w, h);
  if (repeats < 1) throw std::invalid_argument("strata::gl: repeats must be >= 1");
  m.make_current();
  const GlFuncs& g = m.g;
  Impl::Scratch s(&m);

  // A simple per-vertex colour, derived from the vertex index (cheap, deterministic).
  const std::size_t nv = positions.size() / 3;
  std::vector<float> colors(nv * 4);
  for (std::size_t i = 0; i < nv; ++i) {
    colors[i * 4 + 0] = static_cast<float>((i * 37u) % 255u) / 255.0f;
    colors[i * 4 + 1] = static_cast<float>((i * 91u) % 255u) / 255.0f;
    colors[i * 4 + 2] = static_cast<float>((i * 173u) % 255u) / 255.0f;
    colors[i * 4 + 3] = 1.0f;
  }

  const GLuint color = m.texture(s, GL_RGBA8, GL_RGBA, GL_UNSIGNED_BYTE, w, h, "GL_RGBA8");
  const GLuint depth =
      m.texture(s, GL_DEPTH_COMPONENT32F, GL_DEPTH_COMPONENT, GL_FLOAT, w, h, "DEPTH_COMPONENT32F");
  m.framebuffer(s, color, depth, "RGBA8 + DEPTH_COMPONENT32F");
  const GLuint vao = m.mesh(s, positions, &colors);
  m.common_state(w, h);
  g.UseProgram(m.prog_shade);
  m.check("glUseProgram");
  g.UniformMatrix4fv(m.shade_mvp, 1, GL_FALSE, mvp);
  m.check("glUniformMatrix4fv");
  g.BindVertexArray(vao);
  m.check("glBindVertexArray");

  const GLfloat clear_col[4] = {0.f, 0.f, 0.f, 0.f};
  const GLfloat one = 1.0f;
  const GLsizei count = static_cast<GLsizei>(nv);
  auto render = [&] {
    g.ClearBufferfv(GL_COLOR, 0, clear_col);
    m.check("glClearBufferfv(GL_COLOR)");
    g.ClearBufferfv(GL_DEPTH, 0, &one);
    m.check("glClearBufferfv(GL_DEPTH)");
    g.DrawArrays(GL_TRIANGLES, 0, count);
    m.check("glDrawArrays(GL_TRIANGLES)");
    m.finish();
  };

  render(); // warm-up: shader variant compilation, first-touch of buffers and textures
  std::vector<double> ms;
  ms.reserve(static_cast<std::size_t>(repeats));
  for (int r = 0; r < repeats; ++r) {
    const double t0 = now_ms();
    render();
    ms.push_back(now_ms() - t0);
  }
  const double med = median(ms);
  if (ms_each) *ms_each = std::move(ms);
  return med;
}

PeelResult Baseline::depth_peel(const std::vector<float>& positions,
                                const std::vector<float>& colors_rgba, const float mvp[16], int w,
                                int h, int max_layers, int repeats) {
  Impl& m = *impl_;
  m.validate(positions, mvp, w, h);
  const std::size_t ntri = positions.size() / 9;
  if (colors_rgba.size() != ntri * 4)
    throw std::invalid_argument("strata::gl: colors_rgba.size() = " +
                                std::to_string(colors_rgba.size()) + ", expected 4 per triangle (" +
                                std::to_string(ntri * 4) + ")");
  if (repeats < 1) throw std::invalid_argument("strata::gl: repeats must be >= 1");
  if (max_layers < 0) throw std::invalid_argument("strata::gl: max_layers must be >= 0");
  m.make_current();
  const GlFuncs& g = m.g;
  Impl::Scratch s(&m);

  // The triangle colour replicated on its three vertices (flat-shaded in the peel shader).
  std::vector<float> vcol(ntri * 12);
  for (std::size_t t = 0; t < ntri; ++t)
    for (std::size_t v = 0; v < 3; ++v)
      std::copy_n(colors_rgba.data() + t * 4, 4, vcol.data() + (t * 3 + v) * 4);

  const GLuint acc_tex = m.texture(s, GL_RGBA32F, GL_RGBA, GL_FLOAT, w, h, "accumulator RGBA32F");
  const GLuint layer_tex = m.texture(s, GL_RGBA32F, GL_RGBA, GL_FLOAT, w, h, "layer RGBA32F");
  GLuint depth_tex[2];
  for (GLuint& d : depth_tex)
    d = m.texture(s, GL_DEPTH_COMPONENT32F, GL_DEPTH_COMPONENT, GL_FLOAT, w, h,
                  "peel depth DEPTH_COMPONENT32F");
  const GLuint acc_fbo = m.framebuffer(s, acc_tex, 0, "accumulator RGBA32F");
  GLuint peel_fbo[2];
  for (int i = 0; i < 2; ++i)
    peel_fbo[i] = m.framebuffer(s, layer_tex, depth_tex[i], "layer RGBA32F + depth");
  const GLuint vao = m.mesh(s, positions, &vcol);
  GLuint query = 0;
  g.GenQueries(1, &query);
  m.check("glGenQueries");
  s.query.push_back(query);

  m.common_state(w, h);
  g.BlendFunc(GL_ONE_MINUS_DST_ALPHA, GL_ONE); // under operator, premultiplied source
  m.check("glBlendFunc(GL_ONE_MINUS_DST_ALPHA, GL_ONE)");
  g.UseProgram(m.prog_peel);
  m.check("glUseProgram(peel)");
  g.UniformMatrix4fv(m.peel_mvp, 1, GL_FALSE, mvp);
  g.Uniform1i(m.peel_prev, 0);
  m.check("glUniform(peel)");
  g.UseProgram(m.prog_comp);
  m.check("glUseProgram(composite)");
  g.Uniform1i(m.comp_layer, 1);
  m.check("glUniform1i(composite)");
  g.ActiveTexture(GL_TEXTURE1);
  g.BindTexture(GL_TEXTURE_2D, layer_tex);
  m.check("glBindTexture(layer)");
  g.ActiveTexture(GL_TEXTURE0);
  m.check("glActiveTexture");

  const GLsizei count = static_cast<GLsizei>(ntri * 3);
  const GLfloat zero4[4] = {0.f, 0.f, 0.f, 0.f};
  const GLfloat one = 1.0f;
  // Safety net for "until done": classic peeling terminates after the depth complexity, which is
  // at most the triangle count; anything beyond means the depth comparison is not exact.
  const int cap = max_layers > 0 ? max_layers : static_cast<int>(std::min<std::size_t>(ntri + 1, 1u << 20));

  auto run = [&]() -> int {
    g.BindFramebuffer(GL_FRAMEBUFFER, acc_fbo);
    m.check("glBindFramebuffer(accumulator)");
    g.ClearBufferfv(GL_COLOR, 0, zero4);
    m.check("glClearBufferfv(accumulator)");
    int layers = 0;
    for (int pass = 0; pass < cap; ++pass) {
      const int cur = pass & 1;
      // --- peel: nearest fragment strictly behind the previous layer ---
      g.BindFramebuffer(GL_FRAMEBUFFER, peel_fbo[cur]);
      m.check("glBindFramebuffer(peel)");
      g.ClearBufferfv(GL_COLOR, 0, zero4);
      m.check("glClearBufferfv(layer)");
      g.ClearBufferfv(GL_DEPTH, 0, &one);
      m.check("glClearBufferfv(GL_DEPTH)");
      g.UseProgram(m.prog_peel);
      m.check("glUseProgram(peel)");
      g.Uniform1i(m.peel_first, pass == 0 ? 1 : 0);
      m.check("glUniform1i(u_first)");
      g.BindTexture(GL_TEXTURE_2D, pass == 0 ? 0 : depth_tex[cur ^ 1]);
      m.check("glBindTexture(previous depth)");
      g.Disable(GL_BLEND);
      g.Enable(GL_DEPTH_TEST);
      m.check("glEnable(GL_DEPTH_TEST)");
      g.BindVertexArray(vao);
      m.check("glBindVertexArray");
      g.BeginQuery(GL_ANY_SAMPLES_PASSED, query);
      m.check("glBeginQuery(GL_ANY_SAMPLES_PASSED)");
      g.DrawArrays(GL_TRIANGLES, 0, count);
      m.check("glDrawArrays(peel)");
      g.EndQuery(GL_ANY_SAMPLES_PASSED);
      m.check("glEndQuery(GL_ANY_SAMPLES_PASSED)");
      GLuint any = 0;
      g.GetQueryObjectuiv(query, GL_QUERY_RESULT, &any);
      m.check("glGetQueryObjectuiv(GL_QUERY_RESULT)");
      if (!any) break;
      ++layers;
      // --- composite the layer under the accumulator ---
      g.BindFramebuffer(GL_FRAMEBUFFER, acc_fbo);
      m.check("glBindFramebuffer(accumulator)");
      g.UseProgram(m.prog_comp);
      m.check("glUseProgram(composite)");
      g.Disable(GL_DEPTH_TEST);
      g.Enable(GL_BLEND);
      m.check("glEnable(GL_BLEND)");
      g.BindVertexArray(m.empty_vao);
      m.check("glBindVertexArray(empty)");
      g.DrawArrays(GL_TRIANGLES, 0, 3);
      m.check("glDrawArrays(composite)");
    }
    m.finish();
    return layers;
  };

  PeelResult res;
  m.finish();
  res.layers = run(); // warm-up
  res.ms.reserve(static_cast<std::size_t>(repeats));
  for (int r = 0; r < repeats; ++r) {
    const double t0 = now_ms();
    res.layers = run();
    res.ms.push_back(now_ms() - t0);
  }

  g.BindFramebuffer(GL_FRAMEBUFFER, acc_fbo);
  m.check("glBindFramebuffer(accumulator)");
  std::vector<float> gl_rows(static_cast<std::size_t>(w) * static_cast<std::size_t>(h) * 4);
  g.PixelStorei(GL_PACK_ALIGNMENT, 4);
  m.check("glPixelStorei");
  g.ReadPixels(0, 0, w, h, GL_RGBA, GL_FLOAT, gl_rows.data());
  m.check("glReadPixels(GL_RGBA, GL_FLOAT)");
  res.rgba.resize(gl_rows.size());
  const std::size_t row = static_cast<std::size_t>(w) * 4;
  for (std::size_t y = 0; y < static_cast<std::size_t>(h); ++y)
    std::copy_n(gl_rows.data() + (static_cast<std::size_t>(h) - 1 - y) * row, row,
                res.rgba.data() + y * row);
  g.BindTexture(GL_TEXTURE_2D, 0);
  g.Disable(GL_BLEND);
  m.check("glDisable(GL_BLEND)");
  return res;
}

bool Baseline::has_gl43(std::string* why_not) {
  Impl& m = *impl_;
  const bool ok = m.make_current43();
  if (!ok && why_not) *why_not = m.why43;
  return ok;
}

struct OitSetup {
  std::size_t ntri = 0;
  std::vector<float> vcol;  // the triangle colour on its three vertices
};

// The RGBA32F colour attachment 0 of the bound framebuffer, flipped to row 0 = top.
namespace {
std::vector<float> read_rgba_top_down(const GlFuncs& g, Baseline::Impl& m, int w, int h) {
  std::vector<float> rows(static_cast<std::size_t>(w) * static_cast<std::size_t>(h) * 4);
  g.PixelStorei(GL_PACK_ALIGNMENT, 4);
  m.check("glPixelStorei");
  g.ReadPixels(0, 0, w, h, GL_RGBA, GL_FLOAT, rows.data());
  m.check("glReadPixels(GL_RGBA, GL_FLOAT)");
  std::vector<float> out(rows.size());
  const std::size_t row = static_cast<std::size_t>(w) * 4;
  for (std::size_t y = 0; y < static_cast<std::size_t>(h); ++y)
    std::copy_n(rows.data() + (static_cast<std::size_t>(h) - 1 - y) * row, row, out.data() + y * row);
  return out;
}
} // namespace

static OitSetup oit_inputs(Baseline::Impl& m, const std::vector<float>& positions,
                           const std::vector<float>& colors_rgba, const float* mvp, int w, int h,
                           int repeats) {
  m.validate(positions, mvp, w, h);
  OitSetup o;
  o.ntri = positions.size() / 9;
  if (colors_rgba.size() != o.ntri * 4)
    throw std::invalid_argument("strata::gl: colors_rgba.size() = " +
                                std::to_string(colors_rgba.size()) + ", expected 4 per triangle (" +
                                std::to_string(o.ntri * 4) + ")");
  if (repeats < 1) throw std::invalid_argument("strata::gl: repeats must be >= 1");
  if (!m.make_current43()) throw std::runtime_error("strata::gl: no OpenGL 4.3 context: " + m.why43);
  o.vcol.resize(o.ntri * 12);
  for (std::size_t t = 0; t < o.ntri; ++t)
    for (std::size_t v = 0; v < 3; ++v)
      std::copy_n(colors_rgba.data() + t * 4, 4, o.vcol.data() + (t * 3 + v) * 4);
  return o;
}

OitResult Baseline::linked_list(const std::vector<float>& positions,
                                const std::vector<float>& colors_rgba, const float mvp[16], int w,
                                int h, const float background_premul[4], int repeats) {
  Impl& m = *impl_;
  OitSetup in = oit_inputs(m, positions, colors_rgba, mvp, w, h, repeats);
  const GlFuncs& g = m.g;
  const Gl43Funcs& g4 = m.g4;
  Impl::Scratch s(&m);
  const std::size_t npix = static_cast<std::size_t>(w) * static_cast<std::size_t>(h);

  const GLuint out_tex = m.texture(s, GL_RGBA32F, GL_RGBA, GL_FLOAT, w, h, "resolve RGBA32F");
  const GLuint heads = m.texture(s, GL_R32UI, GL_RED_INTEGER, GL_UNSIGNED_INT, w, h, "heads R32UI");
  const GLuint ties = m.texture(s, GL_R32UI, GL_RED_INTEGER, GL_UNSIGNED_INT, w, h, "ties R32UI");
  const GLuint fbo = m.framebuffer(s, out_tex, 0, "resolve RGBA32F");
  const GLuint vao = m.mesh(s, positions, &in.vcol);
  GLuint bufs[2] = {0, 0};  // the atomic counter, the nodes
  g.GenBuffers(2, bufs);
  m.check("glGenBuffers");
  s.buf.insert(s.buf.end(), bufs, bufs + 2);
  const GLuint zero = 0;
  g.BindBuffer(GL_ATOMIC_COUNTER_BUFFER, bufs[0]);
  g.BufferData(GL_ATOMIC_COUNTER_BUFFER, sizeof(GLuint), &zero, GL_DYNAMIC_DRAW);
  m.check("glBufferData(GL_ATOMIC_COUNTER_BUFFER)");
  g4.BindBufferBase(GL_ATOMIC_COUNTER_BUFFER, 0, bufs[0]);
  m.check("glBindBufferBase(GL_ATOMIC_COUNTER_BUFFER)");
  g.BindBuffer(GL_SHADER_STORAGE_BUFFER, bufs[1]);
  g.BufferData(GL_SHADER_STORAGE_BUFFER, 32, nullptr, GL_DYNAMIC_DRAW);  // resized below
  m.check("glBufferData(GL_SHADER_STORAGE_BUFFER)");
  g4.BindBufferBase(GL_SHADER_STORAGE_BUFFER, 1, bufs[1]);
  m.check("glBindBufferBase(GL_SHADER_STORAGE_BUFFER)");
  g4.BindImageTexture(0, heads, 0, GL_FALSE, 0, GL_READ_WRITE, GL_R32UI);
  g4.BindImageTexture(1, ties, 0, GL_FALSE, 0, GL_WRITE_ONLY, GL_R32UI);
  m.check("glBindImageTexture");

  m.common_state(w, h);
  g.Disable(GL_DEPTH_TEST);
  g.DepthMask(GL_FALSE);
  m.check("glDisable(GL_DEPTH_TEST)");
  g.BindFramebuffer(GL_FRAMEBUFFER, fbo);
  m.check("glBindFramebuffer");
  g.UseProgram(m.prog_append);
  g.UniformMatrix4fv(m.append_mvp, 1, GL_FALSE, mvp);
  m.check("glUniformMatrix4fv(append)");
  const GLsizei count = static_cast<GLsizei>(in.ntri * 3);
  const GLuint empty = 0xFFFFFFFFu;

  // --- sizing, untimed: fragments per pixel in the head image, their total in the counter ---
  g4.ClearTexImage(heads, 0, GL_RED_INTEGER, GL_UNSIGNED_INT, &zero);
  m.check("glClearTexImage(heads)");
  g.UseProgram(m.prog_append);
  g4.Uniform1ui(m.append_count_only, 1u);
  m.check("glUniform1ui(u_count_only)");
  g4.ColorMask(GL_FALSE, GL_FALSE, GL_FALSE, GL_FALSE);
  g.BindVertexArray(vao);
  g.DrawArrays(GL_TRIANGLES, 0, count);
  m.check("glDrawArrays(count)");
  g4.MemoryBarrier(GL_ALL_BARRIER_BITS);
  OitResult res;
  {
    GLuint total = 0;
    g4.GetBufferSubData(GL_ATOMIC_COUNTER_BUFFER, 0, sizeof total, &total);
    m.check("glGetBufferSubData(counter)");
    std::vector<GLuint> per_pixel(npix);
    g.BindTexture(GL_TEXTURE_2D, heads);
    g.PixelStorei(GL_PACK_ALIGNMENT, 4);
    g4.GetTexImage(GL_TEXTURE_2D, 0, GL_RED_INTEGER, GL_UNSIGNED_INT, per_pixel.data());
    m.check("glGetTexImage(heads)");
    g.BindTexture(GL_TEXTURE_2D, 0);
    res.fragments = total;
    for (GLuint c : per_pixel) res.max_list = std::max<uint32_t>(res.max_list, c);
  }
  const std::size_t capacity = std::max<std::size_t>(1, res.fragments);
  if (capacity * 32 > static_cast<std::size_t>(std::numeric_limits<GLsizeiptr>::max()))
    throw std::runtime_error("strata::gl: linked list: too many fragments");
  g.BufferData(GL_SHADER_STORAGE_BUFFER, static_cast<GLsizeiptr>(capacity * 32), nullptr, GL_DYNAMIC_DRAW);
  m.check("glBufferData(nodes)");
  g4.BindBufferBase(GL_SHADER_STORAGE_BUFFER, 1, bufs[1]);
  m.check("glBindBufferBase(nodes)");
  const std::string resolve_src = "#version 430 core\n#define MAX_FRAGS " +
                                  std::to_string(std::max<uint32_t>(1, res.max_list)) + "\n" +
                                  kListResolveFs;
  const GLuint resolve = m.program(kCompVs, resolve_src.c_str(), "linked_list resolve");
  struct ProgramGuard {
    const GlFuncs& g;
    GLuint p;
    ~ProgramGuard() { g.DeleteProgram(p); }
  } guard{g, resolve};
  const GLint res_bg = m.uniform(resolve, "u_background");
  const GLint res_ties = m.uniform(resolve, "u_ties");
  g.UseProgram(resolve);
  g4.Uniform4fv(res_bg, 1, background_premul);
  m.check("glUniform4fv(u_background)");
  g.UseProgram(m.prog_append);
  g4.Uniform1ui(m.append_count_only, 0u);
  m.check("glUniform1ui(u_count_only)");

  double mid = 0;
  auto run = [&](bool with_ties) {
    g4.ClearTexImage(heads, 0, GL_RED_INTEGER, GL_UNSIGNED_INT, &empty);
    m.check("glClearTexImage(heads)");
    g4.BufferSubData(GL_ATOMIC_COUNTER_BUFFER, 0, sizeof zero, &zero);
    m.check("glBufferSubData(counter)");
    g.UseProgram(m.prog_append);
    g4.ColorMask(GL_FALSE, GL_FALSE, GL_FALSE, GL_FALSE);
    g.BindVertexArray(vao);
    g.DrawArrays(GL_TRIANGLES, 0, count);
    m.check("glDrawArrays(append)");
    g4.MemoryBarrier(GL_SHADER_IMAGE_ACCESS_BARRIER_BIT | GL_SHADER_STORAGE_BARRIER_BIT);
    m.finish();  // the resolve needs every node anyway; this bound splits the frame's time
    mid = now_ms();
    g4.ColorMask(GL_TRUE, GL_TRUE, GL_TRUE, GL_TRUE);
    g.UseProgram(resolve);
    g4.Uniform1ui(res_ties, with_ties ? 1u : 0u);
    g.BindVertexArray(m.empty_vao43);
    g.DrawArrays(GL_TRIANGLES, 0, 3);
    m.check("glDrawArrays(resolve)");
    m.finish();
  };
  run(false);  // warm-up
  res.ms.reserve(static_cast<std::size_t>(repeats));
  for (int r = 0; r < repeats; ++r) {
    const double t0 = now_ms();
    run(false);
    const double t1 = now_ms();
    res.ms.push_back(t1 - t0);
    res.append_ms.push_back(mid - t0);
    res.resolve_ms.push_back(t1 - mid);
  }
  run(true);  // untimed: the same image, and the pixels with fragments at equal depths
  g4.MemoryBarrier(GL_ALL_BARRIER_BITS);
  res.rgba = read_rgba_top_down(g, m, w, h);
  std::vector<GLuint> tie_rows(npix);
  g.BindTexture(GL_TEXTURE_2D, ties);
  g4.GetTexImage(GL_TEXTURE_2D, 0, GL_RED_INTEGER, GL_UNSIGNED_INT, tie_rows.data());
  m.check("glGetTexImage(ties)");
  g.BindTexture(GL_TEXTURE_2D, 0);
  res.tie.resize(npix);
  const std::size_t W = static_cast<std::size_t>(w);
  for (std::size_t y = 0; y < static_cast<std::size_t>(h); ++y)
    for (std::size_t x = 0; x < W; ++x)
      res.tie[y * W + x] = tie_rows[(static_cast<std::size_t>(h) - 1 - y) * W + x] ? 1 : 0;
  g.DepthMask(GL_TRUE);
  return res;
}

OitResult Baseline::wboit(const std::vector<float>& positions, const std::vector<float>& colors_rgba,
                          const float mvp[16], int w, int h, float near, float far,
                          const float background_premul[4], int repeats) {
  Impl& m = *impl_;
  OitSetup in = oit_inputs(m, positions, colors_rgba, mvp, w, h, repeats);
  const GlFuncs& g = m.g;
  const Gl43Funcs& g4 = m.g4;
  Impl::Scratch s(&m);

  const GLuint accum = m.texture(s, GL_RGBA32F, GL_RGBA, GL_FLOAT, w, h, "accum RGBA32F");
  const GLuint reveal = m.texture(s, GL_R32F, GL_RED, GL_FLOAT, w, h, "revealage R32F");
  const GLuint out_tex = m.texture(s, GL_RGBA32F, GL_RGBA, GL_FLOAT, w, h, "resolve RGBA32F");
  const GLuint acc_fbo = m.framebuffer(s, accum, 0, "accum RGBA32F + revealage R32F");
  g.FramebufferTexture2D(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT1, GL_TEXTURE_2D, reveal, 0);
  m.check("glFramebufferTexture2D(GL_COLOR_ATTACHMENT1)");
  const GLenum draw2[2] = {GL_COLOR_ATTACHMENT0, GL_COLOR_ATTACHMENT1};
  g.DrawBuffers(2, draw2);
  m.check("glDrawBuffers(2)");
  const GLenum st = g.CheckFramebufferStatus(GL_FRAMEBUFFER);
  if (st != GL_FRAMEBUFFER_COMPLETE)
    throw std::runtime_error("strata::gl: wboit framebuffer incomplete: " + fbo_status_name(st));
  const GLuint out_fbo = m.framebuffer(s, out_tex, 0, "resolve RGBA32F");
  const GLuint vao = m.mesh(s, positions, &in.vcol);

  m.common_state(w, h);
  g.Disable(GL_DEPTH_TEST);
  g.DepthMask(GL_FALSE);
  g.UseProgram(m.prog_wboit);
  g.UniformMatrix4fv(m.wboit_mvp, 1, GL_FALSE, mvp);
  g4.Uniform1f(m.wboit_near, near);
  g4.Uniform1f(m.wboit_far, far);
  m.check("glUniform(wboit)");
  g.UseProgram(m.prog_wboit_resolve);
  g4.Uniform4fv(m.wboit_bg, 1, background_premul);
  m.check("glUniform4fv(wboit resolve)");
  const GLsizei count = static_cast<GLsizei>(in.ntri * 3);
  const GLfloat zero4[4] = {0.f, 0.f, 0.f, 0.f}, one4[4] = {1.f, 1.f, 1.f, 1.f};

  auto run = [&] {
    g.BindFramebuffer(GL_FRAMEBUFFER, acc_fbo);
    g.ClearBufferfv(GL_COLOR, 0, zero4);
    g.ClearBufferfv(GL_COLOR, 1, one4);
    m.check("glClearBufferfv(wboit)");
    g.Enable(GL_BLEND);
    g4.BlendFunci(0, GL_ONE, GL_ONE);
    g4.BlendFunci(1, GL_ZERO, GL_ONE_MINUS_SRC_COLOR);
    m.check("glBlendFunci");
    g.UseProgram(m.prog_wboit);
    g.BindVertexArray(vao);
    g.DrawArrays(GL_TRIANGLES, 0, count);
    m.check("glDrawArrays(wboit)");
    g.Disable(GL_BLEND);
    g.BindFramebuffer(GL_FRAMEBUFFER, out_fbo);
    g.UseProgram(m.prog_wboit_resolve);
    g.ActiveTexture(GL_TEXTURE0);
    g.BindTexture(GL_TEXTURE_2D, accum);
    g.ActiveTexture(GL_TEXTURE1);
    g.BindTexture(GL_TEXTURE_2D, reveal);
    g.BindVertexArray(m.empty_vao43);
    g.DrawArrays(GL_TRIANGLES, 0, 3);
    m.check("glDrawArrays(wboit resolve)");
    m.finish();
    g.BindTexture(GL_TEXTURE_2D, 0);
    g.ActiveTexture(GL_TEXTURE0);
    g.BindTexture(GL_TEXTURE_2D, 0);
  };
  OitResult res;
  run();  // warm-up
  res.ms.reserve(static_cast<std::size_t>(repeats));
  for (int r = 0; r < repeats; ++r) {
    const double t0 = now_ms();
    run();
    res.ms.push_back(now_ms() - t0);
  }
  g.BindFramebuffer(GL_FRAMEBUFFER, out_fbo);
  res.rgba = read_rgba_top_down(g, m, w, h);
  g.DepthMask(GL_TRUE);
  return res;
}

} // namespace strata::gl
