#include "trajcat/sim/renderer.h"

#include <GL/osmesa.h>

#include <cstring>
#include <vector>

#include "trajcat/core/error.h"
#include "trajcat/sim/mujoco_model.h"

namespace trajcat::sim {
namespace {

/// An OSMesa context with its colour buffer.
class OsMesaContext {
 public:
  OsMesaContext(int width, int height)
      : width_(width), height_(height), buffer_(static_cast<size_t>(width) * height * 4) {
    context_ = OSMesaCreateContextExt(OSMESA_RGBA, 24, 8, 0, nullptr);
    TRAJCAT_CHECK(context_ != nullptr,
                  "OSMesa could not create an offscreen OpenGL context (is libosmesa6 "
                  "installed?)");
    make_current();
  }
  ~OsMesaContext() { OSMesaDestroyContext(context_); }
  OsMesaContext(const OsMesaContext&) = delete;
  OsMesaContext& operator=(const OsMesaContext&) = delete;

  void make_current() {
    TRAJCAT_CHECK(OSMesaMakeCurrent(context_, buffer_.data(), GL_UNSIGNED_BYTE, width_, height_),
                  "OSMesa could not make its {}x{} context current", width_, height_);
  }

 private:
  OSMesaContext context_ = nullptr;
  int width_;
  int height_;
  std::vector<unsigned char> buffer_;
};

/// mjvScene, freed with mjv_freeScene.
class Scene {
 public:
  Scene(const mjModel* model, int max_geoms) {
    mjv_defaultScene(&scene_);
    mjv_makeScene(model, &scene_, max_geoms);
  }
  ~Scene() { mjv_freeScene(&scene_); }
  Scene(const Scene&) = delete;
  Scene& operator=(const Scene&) = delete;
  mjvScene* get() { return &scene_; }

 private:
  mjvScene scene_;
};

/// mjrContext, freed with mjr_freeContext; needs a current OpenGL context.
class RenderContext {
 public:
  explicit RenderContext(const mjModel* model) {
    mjr_defaultContext(&context_);
    mjr_makeContext(model, &context_, mjFONTSCALE_100);
    mjr_setBuffer(mjFB_OFFSCREEN, &context_);
    TRAJCAT_CHECK(context_.currentBuffer == mjFB_OFFSCREEN,
                  "MuJoCo could not select its offscreen framebuffer under OSMesa");
  }
  ~RenderContext() { mjr_freeContext(&context_); }
  RenderContext(const RenderContext&) = delete;
  RenderContext& operator=(const RenderContext&) = delete;
  mjrContext* get() { return &context_; }

 private:
  mjrContext context_;
};

/// A copy of `model` whose rendering settings follow `quality` (physics untouched: the copy
/// only ever renders).
ModelPtr render_model(const mjModel* model, const RenderQuality& quality) {
  ModelPtr copy(mj_copyModel(nullptr, model));
  TRAJCAT_CHECK(copy != nullptr, "MuJoCo could not copy the model for rendering");
  if (quality.shadow_size > 0) copy->vis.quality.shadowsize = quality.shadow_size;
  if (quality.samples >= 0) copy->vis.quality.offsamples = quality.samples;
  return copy;
}

}  // namespace

struct OffscreenRenderer::State {
  State(const mjModel* m, int w, int h, const RenderQuality& quality)
      : owned(render_model(m, quality)),
        model(owned.get()),
        width(w),
        height(h),
        gl(w, h),
        scene(model, 2000),
        context(model) {
    mjv_defaultOption(&option);
    mjv_defaultCamera(&camera);
    scene.get()->flags[mjRND_SHADOW] = quality.shadows ? 1 : 0;
  }
  ModelPtr owned;
  const mjModel* model;
  int width;
  int height;
  OsMesaContext gl;
  Scene scene;
  RenderContext context;
  mjvOption option;
  mjvCamera camera;
};

OffscreenRenderer::OffscreenRenderer(const mjModel* model, int width, int height,
                                     RenderQuality quality) {
  install_mujoco_error_handlers();
  TRAJCAT_CHECK(width > 0 && height > 0 && width <= model->vis.global.offwidth &&
                    height <= model->vis.global.offheight,
                "render size {}x{}: expected 1..{} x 1..{} (the model's offscreen buffer)", width,
                height, model->vis.global.offwidth, model->vis.global.offheight);
  state_ = std::make_unique<State>(model, width, height, quality);
}

OffscreenRenderer::~OffscreenRenderer() = default;

int OffscreenRenderer::width() const { return state_->width; }
int OffscreenRenderer::height() const { return state_->height; }

Image OffscreenRenderer::render(mjData* data, const std::string& camera) {
  State& s = *state_;
  s.gl.make_current();
  s.camera.type = mjCAMERA_FIXED;
  s.camera.fixedcamid = require_id(s.model, mjOBJ_CAMERA, camera);
  mjv_updateScene(s.model, data, &s.option, nullptr, &s.camera, mjCAT_ALL, s.scene.get());
  mjrRect viewport = {0, 0, s.width, s.height};
  mjr_render(viewport, s.scene.get(), s.context.get());
  Image image;
  image.width = s.width;
  image.height = s.height;
  std::vector<uint8_t> flipped(static_cast<size_t>(s.width) * s.height * 3);
  mjr_readPixels(flipped.data(), nullptr, viewport, s.context.get());
  image.rgb.resize(flipped.size());
  const size_t row = static_cast<size_t>(s.width) * 3;
  for (int y = 0; y < s.height; ++y) {
    std::memcpy(image.rgb.data() + y * row, flipped.data() + (s.height - 1 - y) * row, row);
  }
  return image;
}

}  // namespace trajcat::sim
