#include "dome/recon/carve_gl.h"

#include "dome/datasets/error.h"

#define EGL_EGLEXT_PROTOTYPES
#include <EGL/egl.h>
#include <EGL/eglext.h>
#define GL_GLEXT_PROTOTYPES
#include <GL/glcorearb.h>

#include <algorithm>
#include <cstring>
#include <stdexcept>
#include <vector>

namespace dome::recon {

namespace {

constexpr int kViewStride = 26;  // values per view in the shader's buffer, see packView

const char* kVertexShader = R"(#version 430 core
void main() {
  // One triangle covering the viewport.
  vec2 p = vec2(float((gl_VertexID << 1) & 2), float(gl_VertexID & 2));
  gl_Position = vec4(p * 2.0 - 1.0, 0.0, 1.0);
}
)";

// The fragment shader mirrors SilhouetteViews::inside and VoxelGrid::center
// operation for operation; `precise` forbids fused or reordered arithmetic.
const char* kFragmentShader = R"(
layout(std430, binding = 0) readonly buffer Views { REAL data[]; };
uniform usampler2DArray masks;
uniform int viewCount;
uniform int tolerance;
uniform int slice;
uniform REAL originX, originY, originZ, voxelSize;
layout(location = 0) out uint inside;

bool insideView(int v, precise REAL X, precise REAL Y, precise REAL Z) {
  int b = v * STRIDE;
  precise REAL z = data[b + 8] * X + data[b + 9] * Y + data[b + 10] * Z + data[b + 11];
  if (!(z > REAL(0))) return false;
  precise REAL a = data[b + 0] * X + data[b + 1] * Y + data[b + 2] * Z + data[b + 3];
  precise REAL c = data[b + 4] * X + data[b + 5] * Y + data[b + 6] * Z + data[b + 7];
  precise REAL u, w;
  if (data[b + 22] == REAL(0)) {
    u = a / z;
    w = c / z;
  } else {
    precise REAL x = a / z, y = c / z;
    precise REAL r2 = x * x + y * y;
    precise REAL radial = REAL(1) + r2 * (data[b + 17] + r2 * (data[b + 18] + r2 * data[b + 21]));
    precise REAL xd = x * radial + REAL(2) * data[b + 19] * x * y + data[b + 20] * (r2 + REAL(2) * x * x);
    precise REAL yd = y * radial + data[b + 19] * (r2 + REAL(2) * y * y) + REAL(2) * data[b + 20] * x * y;
    u = data[b + 12] * xd + data[b + 14] * yd + data[b + 15];
    w = data[b + 13] * yd + data[b + 16];
  }
  int ix = int(floor(clamp(u, REAL(-1e6), REAL(1e6)) + REAL(0.5)));
  int iy = int(floor(clamp(w, REAL(-1e6), REAL(1e6)) + REAL(0.5)));
  if (ix < 0 || iy < 0 || ix >= int(data[b + 23]) || iy >= int(data[b + 24])) return false;
  return texelFetch(masks, ivec3(ix, iy, v), 0).r != 0u;
}

// Interval arithmetic as in silhouette_views.cpp (Interval), operation for operation.
IV ivAdd(IV a, IV b) { precise IV r = IV(a.x + b.x, a.y + b.y); return r; }
IV ivAddS(REAL s, IV a) { precise IV r = IV(s + a.x, s + a.y); return r; }
IV ivMul(IV a, IV b) {
  precise REAL p0 = a.x * b.x, p1 = a.x * b.y, p2 = a.y * b.x, p3 = a.y * b.y;
  return IV(min(min(p0, p1), min(p2, p3)), max(max(p0, p1), max(p2, p3)));
}
IV ivMulS(REAL s, IV a) { precise IV r = s >= REAL(0) ? IV(s * a.x, s * a.y) : IV(s * a.y, s * a.x); return r; }
IV ivSquare(IV a) {
  precise REAL l = a.x * a.x, h = a.y * a.y;
  if (a.x >= REAL(0)) return IV(l, h);
  if (a.y <= REAL(0)) return IV(h, l);
  return IV(REAL(0), max(l, h));
}
int pixelIndexOf(REAL p) { return int(floor(clamp(p, REAL(-1e6), REAL(1e6)) + REAL(0.5))); }

// SilhouetteViews::footprintInside: the rectangle of the 8 corners'
// projections (ViewProjection::boxRect with the point margin) holds an
// inside pixel; a cube straddling the camera plane is kept, one behind it is not.
bool footprintView(int v, int i, int j, int k) {
  int b = v * STRIDE;
  precise REAL lo[3], hi[3];
  lo[0] = originX + REAL(i) * voxelSize;
  lo[1] = originY + REAL(j) * voxelSize;
  lo[2] = originZ + REAL(k) * voxelSize;
  for (int a = 0; a < 3; ++a) hi[a] = lo[a] + voxelSize;
  // Seeds only (any bound beyond every value gives the CPU's result).
  REAL zMin = REAL(1e30), zMax = REAL(-1e30);
  REAL aMin = REAL(1e30), aMax = REAL(-1e30), bMin = REAL(1e30), bMax = REAL(-1e30);
  for (int c = 0; c < 8; ++c) {
    precise REAL X = (c & 1) != 0 ? hi[0] : lo[0], Y = (c & 2) != 0 ? hi[1] : lo[1], Z = (c & 4) != 0 ? hi[2] : lo[2];
    precise REAL z = data[b + 8] * X + data[b + 9] * Y + data[b + 10] * Z + data[b + 11];
    zMin = min(zMin, z), zMax = max(zMax, z);
  }
  if (!(zMin > REAL(1e-9lf))) return !(zMax < REAL(-1e-9lf));
  for (int c = 0; c < 8; ++c) {
    precise REAL X = (c & 1) != 0 ? hi[0] : lo[0], Y = (c & 2) != 0 ? hi[1] : lo[1], Z = (c & 4) != 0 ? hi[2] : lo[2];
    precise REAL z = data[b + 8] * X + data[b + 9] * Y + data[b + 10] * Z + data[b + 11];
    precise REAL pa = (data[b + 0] * X + data[b + 1] * Y + data[b + 2] * Z + data[b + 3]) / z;
    precise REAL pb = (data[b + 4] * X + data[b + 5] * Y + data[b + 6] * Z + data[b + 7]) / z;
    aMin = min(aMin, pa), aMax = max(aMax, pa), bMin = min(bMin, pb), bMax = max(bMax, pb);
  }
  precise REAL uMin = aMin, uMax = aMax, vMin = bMin, vMax = bMax;
  if (data[b + 22] != REAL(0)) {
    IV x = IV(aMin, aMax), y = IV(bMin, bMax);
    IV r2 = ivAdd(ivSquare(x), ivSquare(y));
    IV radial = ivAddS(REAL(1), ivMul(r2, ivAddS(data[b + 17], ivMul(r2, ivAddS(data[b + 18], ivMulS(data[b + 21], r2))))));
    IV xy = ivMul(x, y);
    IV xd = ivAdd(ivAdd(ivMul(x, radial), ivMulS(REAL(2) * data[b + 19], xy)),
                  ivMulS(data[b + 20], ivAdd(r2, ivMulS(REAL(2), ivSquare(x)))));
    IV yd = ivAdd(ivAdd(ivMul(y, radial), ivMulS(data[b + 19], ivAdd(r2, ivMulS(REAL(2), ivSquare(y))))),
                  ivMulS(REAL(2) * data[b + 20], xy));
    IV u = ivAdd(ivAdd(ivMulS(data[b + 12], xd), ivMulS(data[b + 14], yd)), IV(data[b + 15], data[b + 15]));
    IV w = ivAdd(ivMulS(data[b + 13], yd), IV(data[b + 16], data[b + 16]));
    uMin = u.x, uMax = u.y, vMin = w.x, vMax = w.y;
  }
  int x0 = max(pixelIndexOf(uMin - REAL(MARGIN)), 0), y0 = max(pixelIndexOf(vMin - REAL(MARGIN)), 0);
  int x1 = min(pixelIndexOf(uMax + REAL(MARGIN)), int(data[b + 23]) - 1);
  int y1 = min(pixelIndexOf(vMax + REAL(MARGIN)), int(data[b + 24]) - 1);
  for (int py = y0; py <= y1; ++py)
    for (int px = x0; px <= x1; ++px)
      if (texelFetch(masks, ivec3(px, py, v), 0).r != 0u) return true;
  return false;
}

void main() {
  int i = int(gl_FragCoord.x), j = int(gl_FragCoord.y);
  precise REAL X = originX + (REAL(i) + REAL(0.5)) * voxelSize;
  precise REAL Y = originY + (REAL(j) + REAL(0.5)) * voxelSize;
  precise REAL Z = originZ + (REAL(slice) + REAL(0.5)) * voxelSize;
  int rejected = 0;
  for (int v = 0; v < viewCount; ++v)
#if CONSERVATIVE
    if (!footprintView(v, i, j, slice) && ++rejected > tolerance) break;
#else
    if (!insideView(v, X, Y, Z) && ++rejected > tolerance) break;
#endif
  inside = rejected <= tolerance ? 1u : 0u;
}
)";

template <typename Real>
void packView(const ViewProjection& p, Real* out) {
  for (int n = 0; n < 12; ++n) out[n] = Real(p.P[n]);
  double rest[] = {p.fx, p.fy, p.skew, p.cx, p.cy, p.k1, p.k2, p.p1, p.p2, p.k3, p.distorted ? 1.0 : 0.0,
                   double(p.width), double(p.height), 0.0};
  for (int n = 0; n < 14; ++n) out[12 + n] = Real(rest[n]);
}

GLuint compile(GLenum type, const std::string& source) {
  GLuint s = glCreateShader(type);
  const char* text = source.c_str();
  glShaderSource(s, 1, &text, nullptr);
  glCompileShader(s);
  GLint ok = 0;
  glGetShaderiv(s, GL_COMPILE_STATUS, &ok);
  if (!ok) {
    char log[4096];
    glGetShaderInfoLog(s, sizeof log, nullptr, log);
    throw std::runtime_error(std::string("GL carver: shader does not compile: ") + log);
  }
  return s;
}

}  // namespace

struct GlCarver::State {
  EGLDisplay display = EGL_NO_DISPLAY;
  EGLContext context = EGL_NO_CONTEXT;
  std::string platform;
  GLuint programs[4] = {0, 0, 0, 0};  // double, float; centre test, then conservative
  GLuint vao = 0;
};

namespace {

struct EglDevice {
  EGLDeviceEXT device;
  bool software;
  std::string name;
};

std::vector<EglDevice> queryEglDevices() {
  std::vector<EglDevice> out;
  auto queryDevices = reinterpret_cast<PFNEGLQUERYDEVICESEXTPROC>(eglGetProcAddress("eglQueryDevicesEXT"));
  auto queryDeviceString = reinterpret_cast<PFNEGLQUERYDEVICESTRINGEXTPROC>(eglGetProcAddress("eglQueryDeviceStringEXT"));
  if (!queryDevices || !queryDeviceString) return out;
  EGLDeviceEXT devices[16];
  EGLint count = 0;
  if (!queryDevices(16, devices, &count)) return out;
  for (EGLint d = 0; d < count; ++d) {
    const char* ext = queryDeviceString(devices[d], EGL_EXTENSIONS);
    const bool software = ext && std::strstr(ext, "EGL_MESA_device_software");
    std::string name = software ? "software (EGL_MESA_device_software)" : "hardware";
    if (!software && ext && std::strstr(ext, "EGL_EXT_device_drm"))
      if (const char* file = queryDeviceString(devices[d], EGL_DRM_DEVICE_FILE_EXT))
        name += std::string(" (DRM ") + file + ")";
    out.push_back({devices[d], software, name});
  }
  return out;
}

}  // namespace

GlPlatform parseGlPlatform(const std::string& name) {
  if (name == "auto") return GlPlatform::Auto;
  if (name == "device") return GlPlatform::Device;
  if (name == "surfaceless") return GlPlatform::Surfaceless;
  throw InputError("GL platform '" + name + "': expected auto, device or surfaceless");
}

std::vector<std::string> eglDevices() {
  std::vector<std::string> names;
  for (const EglDevice& d : queryEglDevices()) names.push_back(d.name);
  return names;
}

GlCarver::GlCarver(GlPlatform platform) : state_(std::make_unique<State>()) {
  State& s = *state_;
  // The device platform: hardware devices first; Mesa's software device only
  // when the device platform is forced (auto prefers surfaceless then, the
  // better-trodden path for llvmpipe).
  if (platform != GlPlatform::Surfaceless) {
    const std::vector<EglDevice> devices = queryEglDevices();
    for (int pass = 0; pass < (platform == GlPlatform::Device ? 2 : 1) && s.display == EGL_NO_DISPLAY; ++pass)
      for (const EglDevice& d : devices) {
        if (d.software != (pass == 1)) continue;
        EGLDisplay dpy = eglGetPlatformDisplay(EGL_PLATFORM_DEVICE_EXT, d.device, nullptr);
        EGLint major, minor;
        if (dpy != EGL_NO_DISPLAY && eglInitialize(dpy, &major, &minor)) {
          s.display = dpy, s.platform = "EGL device, " + d.name;
          break;
        }
      }
    if (platform == GlPlatform::Device && s.display == EGL_NO_DISPLAY)
      throw std::runtime_error("GL carver: no EGL device initialises (" + std::to_string(devices.size()) +
                               " listed by eglQueryDevicesEXT)");
  }
  if (s.display == EGL_NO_DISPLAY && platform != GlPlatform::Device) {
    EGLDisplay dpy = eglGetPlatformDisplay(EGL_PLATFORM_SURFACELESS_MESA, EGL_DEFAULT_DISPLAY, nullptr);
    EGLint major, minor;
    if (dpy != EGL_NO_DISPLAY && eglInitialize(dpy, &major, &minor)) s.display = dpy, s.platform = "EGL surfaceless";
  }
  if (s.display == EGL_NO_DISPLAY)
    throw std::runtime_error("GL carver: EGL cannot initialise: no GPU device and no surfaceless Mesa display (EGL error 0x" +
                             [] { char b[16]; std::snprintf(b, sizeof b, "%x", eglGetError()); return std::string(b); }() + ")");
  if (!eglBindAPI(EGL_OPENGL_API)) throw std::runtime_error("GL carver: EGL has no desktop OpenGL");
  const EGLint configAttribs[] = {EGL_SURFACE_TYPE, EGL_PBUFFER_BIT, EGL_RENDERABLE_TYPE, EGL_OPENGL_BIT, EGL_NONE};
  EGLConfig config;
  EGLint configs = 0;
  if (!eglChooseConfig(s.display, configAttribs, &config, 1, &configs) || configs < 1)
    throw std::runtime_error("GL carver: no EGL config for desktop OpenGL");
  const EGLint contextAttribs[] = {EGL_CONTEXT_MAJOR_VERSION, 4, EGL_CONTEXT_MINOR_VERSION, 3,
                                   EGL_CONTEXT_OPENGL_PROFILE_MASK, EGL_CONTEXT_OPENGL_CORE_PROFILE_BIT, EGL_NONE};
  s.context = eglCreateContext(s.display, config, EGL_NO_CONTEXT, contextAttribs);
  if (s.context == EGL_NO_CONTEXT) throw std::runtime_error("GL carver: cannot create an OpenGL 4.3 core context");
  if (!eglMakeCurrent(s.display, EGL_NO_SURFACE, EGL_NO_SURFACE, s.context))
    throw std::runtime_error("GL carver: cannot make the context current without a surface");

  for (int variant = 0; variant < 4; ++variant) {
    // Separate programs per mode, so that the centre test's shader carries
    // none of the footprint code.
    const int precision = variant & 1, conservative = variant >> 1;
    char margin[64];
    std::snprintf(margin, sizeof margin, "%.17g", kPointMarginPx);
    std::string header = std::string("#version 430 core\n#define REAL ") + (precision == 0 ? "double" : "float") +
                         "\n#define STRIDE " + std::to_string(kViewStride) + "\n#define MARGIN " + margin + "lf\n#define IV " + (precision == 0 ? "dvec2" : "vec2") +
                         "\n#define CONSERVATIVE " + std::to_string(conservative) + "\n";
    GLuint vs = compile(GL_VERTEX_SHADER, kVertexShader), fs = compile(GL_FRAGMENT_SHADER, header + kFragmentShader);
    GLuint program = glCreateProgram();
    glAttachShader(program, vs);
    glAttachShader(program, fs);
    glLinkProgram(program);
    glDeleteShader(vs);
    glDeleteShader(fs);
    GLint ok = 0;
    glGetProgramiv(program, GL_LINK_STATUS, &ok);
    if (!ok) throw std::runtime_error("GL carver: program does not link");
    s.programs[variant] = program;
  }
  glGenVertexArrays(1, &s.vao);
}

GlCarver::~GlCarver() {
  State& s = *state_;
  if (s.display == EGL_NO_DISPLAY) return;
  if (s.context != EGL_NO_CONTEXT) {
    eglMakeCurrent(s.display, EGL_NO_SURFACE, EGL_NO_SURFACE, s.context);
    for (GLuint p : s.programs)
      if (p) glDeleteProgram(p);
    if (s.vao) glDeleteVertexArrays(1, &s.vao);
    eglMakeCurrent(s.display, EGL_NO_SURFACE, EGL_NO_SURFACE, EGL_NO_CONTEXT);
    eglDestroyContext(s.display, s.context);
  }
  // The display is left initialised (EGL displays are per process and a
  // later GlCarver reuses it): eglTerminate unloads Mesa's driver, whose
  // few process-lifetime allocations LeakSanitizer then reports as leaks.
  eglReleaseThread();
}

std::string GlCarver::description() const {
  eglMakeCurrent(state_->display, EGL_NO_SURFACE, EGL_NO_SURFACE, state_->context);
  const char* renderer = reinterpret_cast<const char*>(glGetString(GL_RENDERER));
  return state_->platform + " (" + (renderer ? renderer : "?") + ")";
}

Occupancy GlCarver::carve(const SilhouetteViews& views, const VoxelGrid& grid, const CarveOptions& options,
                          const GlCarveOptions& glOptions, ProgressBar* progress) {
  if (grid.dims.minCoeff() < 1) throw InputError("voxel grid has no voxels");
  State& s = *state_;
  eglMakeCurrent(s.display, EGL_NO_SURFACE, EGL_NO_SURFACE, s.context);
  GLint maxSize = 0, maxLayers = 0;
  glGetIntegerv(GL_MAX_TEXTURE_SIZE, &maxSize);
  glGetIntegerv(GL_MAX_ARRAY_TEXTURE_LAYERS, &maxLayers);
  int maskW = 1, maskH = 1;
  for (size_t v = 0; v < views.size(); ++v)
    maskW = std::max(maskW, views.mask(v).width), maskH = std::max(maskH, views.mask(v).height);
  if (maskW > maxSize || maskH > maxSize || int(views.size()) > maxLayers || grid.dims.x() > maxSize ||
      grid.dims.y() > maxSize)
    throw InputError("GL carver: masks or grid slices exceed the GL texture limits (" + std::to_string(maxSize) + " px, " +
                     std::to_string(maxLayers) + " layers)");
  const bool useDouble = glOptions.precision == GlPrecision::Double;
  const GLuint program = s.programs[(useDouble ? 0 : 1) + (options.conservative ? 2 : 0)];

  // Silhouettes as layers of an unsigned-integer texture array, fetched per texel (no filtering).
  GLuint masks = 0, viewBuffer = 0, target = 0, fbo = 0;
  glGenTextures(1, &masks);
  glBindTexture(GL_TEXTURE_2D_ARRAY, masks);
  glTexStorage3D(GL_TEXTURE_2D_ARRAY, 1, GL_R8UI, maskW, maskH, GLsizei(std::max<size_t>(views.size(), 1)));
  glPixelStorei(GL_UNPACK_ALIGNMENT, 1);
  for (size_t v = 0; v < views.size(); ++v) {
    const Mask& m = views.mask(v);
    glTexSubImage3D(GL_TEXTURE_2D_ARRAY, 0, 0, 0, GLint(v), m.width, m.height, 1, GL_RED_INTEGER, GL_UNSIGNED_BYTE,
                    m.pixels.data());
  }
  glTexParameteri(GL_TEXTURE_2D_ARRAY, GL_TEXTURE_MIN_FILTER, GL_NEAREST);
  glTexParameteri(GL_TEXTURE_2D_ARRAY, GL_TEXTURE_MAG_FILTER, GL_NEAREST);

  glGenBuffers(1, &viewBuffer);
  glBindBuffer(GL_SHADER_STORAGE_BUFFER, viewBuffer);
  if (useDouble) {
    std::vector<double> data(std::max<size_t>(views.size(), 1) * kViewStride, 0.0);
    for (size_t v = 0; v < views.size(); ++v) packView(views.projection(v), &data[v * kViewStride]);
    glBufferData(GL_SHADER_STORAGE_BUFFER, GLsizeiptr(data.size() * sizeof(double)), data.data(), GL_STATIC_DRAW);
  } else {
    std::vector<float> data(std::max<size_t>(views.size(), 1) * kViewStride, 0.f);
    for (size_t v = 0; v < views.size(); ++v) packView(views.projection(v), &data[v * kViewStride]);
    glBufferData(GL_SHADER_STORAGE_BUFFER, GLsizeiptr(data.size() * sizeof(float)), data.data(), GL_STATIC_DRAW);
  }
  glBindBufferBase(GL_SHADER_STORAGE_BUFFER, 0, viewBuffer);

  // One slice of the grid as the render target.
  const int nx = grid.dims.x(), ny = grid.dims.y(), nz = grid.dims.z();
  glGenTextures(1, &target);
  glBindTexture(GL_TEXTURE_2D, target);
  glTexStorage2D(GL_TEXTURE_2D, 1, GL_R8UI, nx, ny);
  glGenFramebuffers(1, &fbo);
  glBindFramebuffer(GL_FRAMEBUFFER, fbo);
  glFramebufferTexture2D(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT0, GL_TEXTURE_2D, target, 0);
  if (glCheckFramebufferStatus(GL_FRAMEBUFFER) != GL_FRAMEBUFFER_COMPLETE)
    throw std::runtime_error("GL carver: slice framebuffer incomplete");

  glUseProgram(program);
  glActiveTexture(GL_TEXTURE0);
  glBindTexture(GL_TEXTURE_2D_ARRAY, masks);
  glUniform1i(glGetUniformLocation(program, "masks"), 0);
  glUniform1i(glGetUniformLocation(program, "viewCount"), GLint(views.size()));
  glUniform1i(glGetUniformLocation(program, "tolerance"), options.tolerance);
  const char* names[4] = {"originX", "originY", "originZ", "voxelSize"};
  const double values[4] = {grid.origin.x(), grid.origin.y(), grid.origin.z(), grid.voxelSize};
  for (int n = 0; n < 4; ++n) {
    GLint at = glGetUniformLocation(program, names[n]);
    if (useDouble) glUniform1d(at, values[n]);
    else glUniform1f(at, float(values[n]));
  }
  const GLint sliceAt = glGetUniformLocation(program, "slice");
  glViewport(0, 0, nx, ny);
  glDisable(GL_DEPTH_TEST);
  glDisable(GL_BLEND);
  glBindVertexArray(s.vao);
  glPixelStorei(GL_PACK_ALIGNMENT, 1);

  Occupancy out{grid, {}};
  out.inside.assign(grid.count(), 0);
  for (int k = 0; k < nz; ++k) {
    glUniform1i(sliceAt, k);
    glDrawArrays(GL_TRIANGLES, 0, 3);
    // Row j of the slice is framebuffer row j (gl_FragCoord.y = j + 0.5).
    glReadPixels(0, 0, nx, ny, GL_RED_INTEGER, GL_UNSIGNED_BYTE, &out.inside[grid.index(0, 0, k)]);
    advance(progress);
  }
  GLenum error = glGetError();
  glDeleteFramebuffers(1, &fbo);
  glDeleteTextures(1, &target);
  glDeleteTextures(1, &masks);
  glDeleteBuffers(1, &viewBuffer);
  if (error != GL_NO_ERROR) throw std::runtime_error("GL carver: OpenGL error 0x" + std::to_string(error));
  return out;
}

}  // namespace dome::recon
