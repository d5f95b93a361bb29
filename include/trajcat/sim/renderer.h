#pragma once
/// Offscreen rendering of a MuJoCo scene through OSMesa (software OpenGL; no window, no display
/// server). One renderer owns an OSMesa context, a MuJoCo scene and a MuJoCo render context,
/// all released in its destructor.

#include <memory>
#include <string>

#include <mujoco/mujoco.h>

#include "trajcat/sim/image.h"

namespace trajcat::sim {

/// What a frame costs in software rendering. The model's own settings (4096² shadow map,
/// 4× multisampling in trajcat scenes) suit videos for people; a camera observation rendered
/// at every control step needs far less (docs/sim.md measures both).
struct RenderQuality {
  int shadow_size = 0;  ///< shadow-map edge in pixels; 0 = the model's (visual/quality)
  int samples = -1;     ///< multisamples per pixel; -1 = the model's
  bool shadows = true;  ///< false: no shadow pass at all

  /// Shadows from a 1024² map, no multisampling: the camera-observation setting.
  static RenderQuality observation() { return {1024, 0, true}; }
};

class OffscreenRenderer {
 public:
  /// width × height pixels, at most the model's offscreen buffer (visual/global offwidth,
  /// offheight; 1280 × 960 in trajcat scenes). The renderer draws from its own copy of `model`
  /// with `quality` applied, so it must be given the state (mjData) of the same model. Throws
  /// trajcat::Error when OSMesa cannot create a context or the size is out of range.
  OffscreenRenderer(const mjModel* model, int width, int height, RenderQuality quality = {});
  ~OffscreenRenderer();
  OffscreenRenderer(const OffscreenRenderer&) = delete;
  OffscreenRenderer& operator=(const OffscreenRenderer&) = delete;

  int width() const;
  int height() const;

  /// Renders `data` (forward-computed) from the model camera named `camera`; throws
  /// trajcat::Error naming the camera when the model has none by that name.
  Image render(mjData* data, const std::string& camera);

 private:
  struct State;
  std::unique_ptr<State> state_;
};

}  // namespace trajcat::sim
