// Headless rendering of a MuJoCo scene from one of its cameras into RGB pixels.
//
// The OpenGL context comes from EGL without any window system (Mesa's surfaceless platform: the
// GPU's render node where there is one, llvmpipe on the CPU otherwise), so the simulator renders
// in containers and CI machines that have no display. MuJoCo draws into its own offscreen
// framebuffer, whose size is fixed by the model's <visual><global offwidth offheight/>.
#pragma once

#include <mujoco/mujoco.h>

#include <cstdint>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include "perception/image.h"

namespace slv::sim {

// A failed EGL or MuJoCo step; the message names the step and, for EGL, the error code.
class RenderError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// One EGL context with MuJoCo's scene and GPU resources for one model. Creating it costs far more
// than a frame, so keep one per model and reuse it. A GL context can be current on only one
// thread: every call must come from the thread that constructed the Renderer (others throw
// std::logic_error), and that thread should also destroy it.
class Renderer {
 public:
  // Keeps `model`, which must outlive the Renderer. `max_geoms` bounds the scene's geometry
  // count (mjv_makeScene). Throws RenderError if EGL or MuJoCo cannot set up.
  explicit Renderer(const mjModel* model, int max_geoms = 2000);
  ~Renderer();
  Renderer(const Renderer&) = delete;
  Renderer& operator=(const Renderer&) = delete;

  // Renders `data` (a state of the model given to the constructor, with mj_forward or mj_step
  // done) from the named camera at width x height. Throws std::invalid_argument for an unknown
  // camera or a size outside 1..max_width() x 1..max_height(), std::logic_error from a thread
  // other than the owner, RenderError when OpenGL fails. `data` is only read.
  Image render(const mjData* data, const std::string& camera_name, int width, int height);

  // The same view as a label image: for each pixel (rows top first) the id of the model geom seen
  // there, or -1 for none (the sky). Ground truth for tests of perception; same errors as render().
  std::vector<int> render_geom_ids(const mjData* data, const std::string& camera_name, int width,
                                   int height);

  // The model's offscreen buffer size: the largest image render() can produce.
  int max_width() const { return context_.offWidth; }
  int max_height() const { return context_.offHeight; }
  // Which EGL platform was used ("surfaceless", "device" or "default") and the GL renderer string
  // (e.g. "llvmpipe (LLVM 15.0.6, 256 bits)"), for logs and bug reports.
  const std::string& egl_platform() const { return egl_platform_; }
  const std::string& gl_renderer() const { return gl_renderer_; }

 private:
  void check_thread(const char* what) const;
  // Renders into bottom-first RGB rows; `segment` colours each geom by its scene index + 1.
  std::vector<uint8_t> render_rows(const mjData* data, const std::string& camera_name, int width,
                                   int height, bool segment, const char* who);
  void make_current();
  void release();

  const mjModel* model_;
  std::thread::id owner_;
  // EGLDisplay and EGLContext, opaque here so that callers do not pull in the EGL headers.
  void* display_ = nullptr;
  void* egl_context_ = nullptr;
  std::string egl_platform_;
  std::string gl_renderer_;
  mjvScene scene_;
  mjrContext context_;
  mjvOption option_;
  bool scene_made_ = false;
  bool context_made_ = false;
};

}  // namespace slv::sim
