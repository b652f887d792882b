#include "renderer.h"

#include <EGL/egl.h>
#include <EGL/eglext.h>

#include <algorithm>
#include <cctype>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <map>
#include <mutex>
#include <sstream>

namespace slv::sim {
namespace {

std::string egl_error_name(EGLint code) {
  static const std::map<EGLint, const char*> kNames = {
      {EGL_SUCCESS, "EGL_SUCCESS"},
      {EGL_NOT_INITIALIZED, "EGL_NOT_INITIALIZED"},
      {EGL_BAD_ACCESS, "EGL_BAD_ACCESS"},
      {EGL_BAD_ALLOC, "EGL_BAD_ALLOC"},
      {EGL_BAD_ATTRIBUTE, "EGL_BAD_ATTRIBUTE"},
      {EGL_BAD_CONFIG, "EGL_BAD_CONFIG"},
      {EGL_BAD_CONTEXT, "EGL_BAD_CONTEXT"},
      {EGL_BAD_CURRENT_SURFACE, "EGL_BAD_CURRENT_SURFACE"},
      {EGL_BAD_DISPLAY, "EGL_BAD_DISPLAY"},
      {EGL_BAD_MATCH, "EGL_BAD_MATCH"},
      {EGL_BAD_NATIVE_PIXMAP, "EGL_BAD_NATIVE_PIXMAP"},
      {EGL_BAD_NATIVE_WINDOW, "EGL_BAD_NATIVE_WINDOW"},
      {EGL_BAD_PARAMETER, "EGL_BAD_PARAMETER"},
      {EGL_BAD_SURFACE, "EGL_BAD_SURFACE"},
      {EGL_CONTEXT_LOST, "EGL_CONTEXT_LOST"},
  };
  char hex[16];
  std::snprintf(hex, sizeof hex, "0x%04x", static_cast<unsigned>(code));
  const auto known = kNames.find(code);
  return known == kNames.end() ? hex : std::string(known->second) + " (" + hex + ")";
}

// Reads eglGetError() at once: any later EGL call would overwrite it.
[[noreturn]] void throw_egl(const std::string& step) {
  const EGLint code = eglGetError();
  throw RenderError("EGL: " + step + " failed with " + egl_error_name(code));
}

bool has_extension(const char* list, const std::string& name) {
  if (list == nullptr) return false;
  std::istringstream words(list);
  std::string word;
  while (words >> word) {
    if (word == name) return true;
  }
  return false;
}

// EGL hands out one EGLDisplay per platform and device for the whole process, and eglTerminate
// ends it for every user; counting the Renderers on each display keeps one from pulling it away
// from another.
std::mutex display_mutex;
std::map<EGLDisplay, int> display_users;

bool initialize(EGLDisplay display) {
  if (display == EGL_NO_DISPLAY) return false;
  EGLint major = 0, minor = 0;
  if (!eglInitialize(display, &major, &minor)) return false;
  ++display_users[display];
  return true;
}

void release_display(EGLDisplay display) {
  std::lock_guard<std::mutex> lock(display_mutex);
  if (--display_users[display] > 0) return;
  display_users.erase(display);
  eglTerminate(display);
}

// Surfaceless first: it needs neither a display server nor a device node of a given vendor, and
// Mesa picks a GPU render node when one is there, llvmpipe otherwise. The device platform serves
// drivers without it (NVIDIA's), the default display is the last resort.
EGLDisplay open_display(std::string* platform) {
  std::lock_guard<std::mutex> lock(display_mutex);
  const char* client = eglQueryString(EGL_NO_DISPLAY, EGL_EXTENSIONS);
  auto get_platform_display = reinterpret_cast<PFNEGLGETPLATFORMDISPLAYEXTPROC>(
      eglGetProcAddress("eglGetPlatformDisplayEXT"));
  std::string tried;
  if (get_platform_display != nullptr && has_extension(client, "EGL_MESA_platform_surfaceless")) {
    EGLDisplay d =
        get_platform_display(EGL_PLATFORM_SURFACELESS_MESA, EGL_DEFAULT_DISPLAY, nullptr);
    if (initialize(d)) {
      *platform = "surfaceless";
      return d;
    }
    tried += " surfaceless: " + egl_error_name(eglGetError()) + ";";
  }
  auto query_devices =
      reinterpret_cast<PFNEGLQUERYDEVICESEXTPROC>(eglGetProcAddress("eglQueryDevicesEXT"));
  if (get_platform_display != nullptr && query_devices != nullptr &&
      has_extension(client, "EGL_EXT_platform_device")) {
    EGLDeviceEXT devices[16];
    EGLint count = 0;
    if (query_devices(16, devices, &count)) {
      for (EGLint i = 0; i < count; ++i) {
        EGLDisplay d = get_platform_display(EGL_PLATFORM_DEVICE_EXT, devices[i], nullptr);
        if (initialize(d)) {
          *platform = "device";
          return d;
        }
      }
    }
    tried += " device: " + egl_error_name(eglGetError()) + ";";
  }
  EGLDisplay d = eglGetDisplay(EGL_DEFAULT_DISPLAY);
  if (initialize(d)) {
    *platform = "default";
    return d;
  }
  tried += " default: " + egl_error_name(eglGetError());
  throw RenderError("EGL: no display could be initialized (tried" + tried + ")");
}

// A context that is never drawn to through EGL only needs to support desktop OpenGL: MuJoCo
// renders into its own framebuffer object. Configless contexts cover drivers that offer no
// pbuffer-capable config.
EGLContext create_context(EGLDisplay display) {
  if (!eglBindAPI(EGL_OPENGL_API)) throw_egl("eglBindAPI(EGL_OPENGL_API)");
  // clang-format off
  const EGLint attributes[] = {EGL_RED_SIZE, 8, EGL_GREEN_SIZE, 8, EGL_BLUE_SIZE, 8,
                               EGL_RENDERABLE_TYPE, EGL_OPENGL_BIT,
                               EGL_SURFACE_TYPE, EGL_PBUFFER_BIT,
                               EGL_NONE};
  // clang-format on
  EGLConfig config = nullptr;
  EGLint count = 0;
  if (!eglChooseConfig(display, attributes, &config, 1, &count)) throw_egl("eglChooseConfig");
  const char* extensions = eglQueryString(display, EGL_EXTENSIONS);
  if (count == 0) {
    if (!has_extension(extensions, "EGL_KHR_no_config_context")) {
      throw RenderError("EGL: eglChooseConfig found no OpenGL config");
    }
    config = EGL_NO_CONFIG_KHR;
  }
  if (!has_extension(extensions, "EGL_KHR_surfaceless_context")) {
    throw RenderError("EGL: the display lacks EGL_KHR_surfaceless_context");
  }
  // No version attributes: that gives the compatibility profile, which MuJoCo's fixed-function
  // renderer needs.
  EGLContext context = eglCreateContext(display, config, EGL_NO_CONTEXT, nullptr);
  if (context == EGL_NO_CONTEXT) throw_egl("eglCreateContext");
  return context;
}

std::string gl_renderer_name() {
  using GetString = const unsigned char* (*)(unsigned);
  constexpr unsigned kGlRenderer = 0x1F01;
  auto get_string = reinterpret_cast<GetString>(eglGetProcAddress("glGetString"));
  const unsigned char* name = get_string != nullptr ? get_string(kGlRenderer) : nullptr;
  return name != nullptr ? reinterpret_cast<const char*>(name) : "unknown";
}

// MuJoCo reports errors through mju_user_error and, without a handler, exits the process. Inside
// mujoco_step() the handler throws instead (MuJoCo is C built with unwind tables, so the exception
// passes through its frames); elsewhere, and on other threads, the handler installed before runs,
// or the process exits with the message as MuJoCo's default would. A handler installed later
// replaces this one: it then decides what a MuJoCo error in the renderer does.
thread_local int trap_depth = 0;
void (*previous_error_handler)(const char*) = nullptr;

void on_mujoco_error(const char* message) {
  if (trap_depth > 0) throw RenderError(std::string("MuJoCo: ") + message);
  if (previous_error_handler != nullptr) {
    previous_error_handler(message);
    return;
  }
  std::fprintf(stderr, "MuJoCo error: %s\n", message);
  std::exit(EXIT_FAILURE);
}

// Runs MuJoCo calls, turning a MuJoCo error into a RenderError that names `step`.
template <typename Calls>
void mujoco_step(const char* step, Calls calls) {
  static std::once_flag installed;
  std::call_once(installed, [] {
    previous_error_handler = mju_user_error;
    mju_user_error = on_mujoco_error;
  });
  struct Depth {
    Depth() { ++trap_depth; }
    ~Depth() { --trap_depth; }
  } depth;
  try {
    calls();
  } catch (const RenderError& e) {
    throw RenderError(std::string(step) + ": " + e.what());
  }
}

}  // namespace

Renderer::Renderer(const mjModel* model, int max_geoms)
    : model_(model), owner_(std::this_thread::get_id()) {
  if (model == nullptr) throw std::invalid_argument("Renderer: model is null");
  mjv_defaultScene(&scene_);
  mjr_defaultContext(&context_);
  mjv_defaultOption(&option_);
  display_ = open_display(&egl_platform_);
  try {
    egl_context_ = create_context(display_);
    if (!eglMakeCurrent(display_, EGL_NO_SURFACE, EGL_NO_SURFACE, egl_context_)) {
      throw_egl("eglMakeCurrent (surfaceless)");
    }
    gl_renderer_ = gl_renderer_name();
    mujoco_step("mjv_makeScene", [&] { mjv_makeScene(model_, &scene_, max_geoms); });
    scene_made_ = true;
    // Set before the call: mjr_freeContext copes with a half-made context.
    context_made_ = true;
    mujoco_step("mjr_makeContext", [&] { mjr_makeContext(model_, &context_, mjFONTSCALE_100); });
    mujoco_step("mjr_setBuffer", [&] { mjr_setBuffer(mjFB_OFFSCREEN, &context_); });
    if (context_.currentBuffer != mjFB_OFFSCREEN || context_.offWidth <= 0) {
      throw RenderError("mjr_setBuffer: MuJoCo has no offscreen buffer (offwidth/offheight)");
    }
  } catch (...) {
    release();
    throw;
  }
}

Renderer::~Renderer() {
  release();
}

// GL objects can only be freed where the context can be current; from a foreign thread they are
// left to die with the EGL context.
void Renderer::release() {
  const bool on_owner = std::this_thread::get_id() == owner_;
  if (context_made_ && on_owner && eglBindAPI(EGL_OPENGL_API) &&
      eglMakeCurrent(display_, EGL_NO_SURFACE, EGL_NO_SURFACE, egl_context_)) {
    mjr_freeContext(&context_);
  }
  context_made_ = false;
  if (scene_made_) mjv_freeScene(&scene_);
  scene_made_ = false;
  if (egl_context_ != nullptr) {
    if (on_owner && eglGetCurrentContext() == egl_context_) {
      eglMakeCurrent(display_, EGL_NO_SURFACE, EGL_NO_SURFACE, EGL_NO_CONTEXT);
    }
    eglDestroyContext(display_, egl_context_);
    egl_context_ = nullptr;
  }
  if (display_ != nullptr) release_display(display_);
  display_ = nullptr;
}

void Renderer::check_thread(const char* what) const {
  if (std::this_thread::get_id() != owner_) {
    throw std::logic_error(std::string("Renderer::") + what +
                           " called from a thread other than the one that created the Renderer: "
                           "its OpenGL context is current only on that thread");
  }
}

// Another Renderer on the same thread may have made its own context current since.
void Renderer::make_current() {
  if (!eglBindAPI(EGL_OPENGL_API)) throw_egl("eglBindAPI(EGL_OPENGL_API)");
  if (eglGetCurrentContext() == egl_context_) return;
  if (!eglMakeCurrent(display_, EGL_NO_SURFACE, EGL_NO_SURFACE, egl_context_)) {
    throw_egl("eglMakeCurrent (surfaceless)");
  }
}

std::vector<uint8_t> Renderer::render_rows(const mjData* data, const std::string& camera_name,
                                           int width, int height, bool segment, const char* who) {
  check_thread(who);
  if (data == nullptr) throw std::invalid_argument(std::string(who) + ": data is null");
  const int camera = mj_name2id(model_, mjOBJ_CAMERA, camera_name.c_str());
  if (camera < 0) {
    std::string known;
    for (int i = 0; i < model_->ncam; ++i) {
      const char* name = mj_id2name(model_, mjOBJ_CAMERA, i);
      known += std::string(i > 0 ? ", " : "") + "\"" + (name != nullptr ? name : "") + "\"";
    }
    throw std::invalid_argument(std::string(who) + ": no camera named \"" + camera_name +
                                "\" in the model (cameras: " + (known.empty() ? "none" : known) +
                                ")");
  }
  if (width < 1 || height < 1 || width > max_width() || height > max_height()) {
    throw std::invalid_argument(
        std::string(who) + ": size " + std::to_string(width) + "x" + std::to_string(height) +
        " is outside the model's offscreen buffer 1x1.." + std::to_string(max_width()) + "x" +
        std::to_string(max_height()) + " (raise <visual><global offwidth offheight/>)");
  }
  make_current();

  mjvCamera view;
  mjv_defaultCamera(&view);
  view.type = mjCAMERA_FIXED;
  view.fixedcamid = camera;
  const mjrRect viewport = {0, 0, width, height};
  std::vector<uint8_t> bottom_first(3 * static_cast<size_t>(width) * height);
  mujoco_step(who, [&] {
    // mjv_updateScene takes mjData* for historical reasons; it leaves the state as it was.
    mjv_updateScene(model_, const_cast<mjData*>(data), &option_, nullptr, &view, mjCAT_ALL,
                    &scene_);
    scene_.flags[mjRND_SEGMENT] = scene_.flags[mjRND_IDCOLOR] = segment;
    mjr_setBuffer(mjFB_OFFSCREEN, &context_);
    mjr_render(viewport, &scene_, &context_);
    scene_.flags[mjRND_SEGMENT] = scene_.flags[mjRND_IDCOLOR] = 0;
    mjr_readPixels(bottom_first.data(), nullptr, viewport, &context_);
  });
  if (const int gl_error = mjr_getError(); gl_error != 0) {
    char hex[16];
    std::snprintf(hex, sizeof hex, "0x%04x", static_cast<unsigned>(gl_error));
    throw RenderError(std::string(who) + ": OpenGL error " + hex);
  }
  return bottom_first;
}

Image Renderer::render(const mjData* data, const std::string& camera_name, int width, int height) {
  const std::vector<uint8_t> bottom_first =
      render_rows(data, camera_name, width, height, false, "Renderer::render");
  // OpenGL's rows start at the bottom; images start at the top.
  Image image{width, height, std::vector<uint8_t>(bottom_first.size())};
  const size_t row_bytes = 3 * static_cast<size_t>(width);
  for (int row = 0; row < height; ++row) {
    std::memcpy(image.rgb.data() + row * row_bytes,
                bottom_first.data() + (height - 1 - row) * row_bytes, row_bytes);
  }
  return image;
}

std::vector<int> Renderer::render_geom_ids(const mjData* data, const std::string& camera_name,
                                           int width, int height) {
  const std::vector<uint8_t> bottom_first =
      render_rows(data, camera_name, width, height, true, "Renderer::render_geom_ids");
  std::vector<int> ids(static_cast<size_t>(width) * height, -1);
  for (int row = 0; row < height; ++row) {
    for (int x = 0; x < width; ++x) {
      const uint8_t* p = bottom_first.data() + 3 * (static_cast<size_t>(row) * width + x);
      // MuJoCo's ID colour: scene geom index + 1 in the 24 bits of R, G, B (0 is no geom).
      const int segid = (p[0] | p[1] << 8 | p[2] << 16) - 1;
      if (segid < 0 || segid >= scene_.ngeom) continue;
      const mjvGeom& g = scene_.geoms[segid];
      if (g.objtype == mjOBJ_GEOM) ids[static_cast<size_t>(height - 1 - row) * width + x] = g.objid;
    }
  }
  return ids;
}

}  // namespace slv::sim
