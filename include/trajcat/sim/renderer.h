#pragma once
/// Offscreen rendering of a MuJoCo scene through OSMesa (software OpenGL; no window, no display
/// server). One renderer owns an OSMesa context, a MuJoCo scene and a MuJoCo render context,
/// all released in its destructor.

#include <memory>
#include <string>

#include <mujoco/mujoco.h>

#include "trajcat/sim/image.h"

namespace trajcat::sim {

class OffscreenRenderer {
 public:
  /// width × height pixels, at most the model's offscreen buffer (visual/global offwidth,
  /// offheight; 1280 × 960 in trajcat scenes). Throws trajcat::Error when OSMesa cannot create
  /// a context or the size is out of range.
  OffscreenRenderer(const mjModel* model, int width, int height);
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
