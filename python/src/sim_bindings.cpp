// trajcat.sim: the MuJoCo tasks with the Gymnasium conventions (reset → obs, info; step →
// obs, reward, terminated, truncated, info; render → RGB array).
#include <memory>
#include <optional>

#include <pybind11/stl.h>

#include "bindings.h"
#include "trajcat/core/error.h"
#include "trajcat/sim/env.h"
#include "trajcat/sim/renderer.h"

namespace trajcat::python {
namespace {

py::dict observation_dict(const sim::Observation& obs) {
  py::dict out;
  for (const auto& [name, values] : obs) {
    py::array_t<float> a(static_cast<py::ssize_t>(values.size()));
    std::copy(values.begin(), values.end(), a.mutable_data());
    out[py::str(name)] = a;
  }
  return out;
}

py::dict info_dict(const sim::StepInfo& i) {
  py::dict d;
  d["success"] = i.success;
  d["time_limit"] = i.time_limit;
  d["clipped"] = i.clipped;
  d["speed_clipped"] = i.speed_clipped;
  d["step"] = i.step;
  d["time_s"] = i.time_s;
  return d;
}

/// A task at a control rate, Gym-style. Seeds: reset(seed) or, without one, the last seed + 1.
class PyEnv {
 public:
  PyEnv(const std::string& task, double fs, std::optional<uint64_t> seed, double time_limit_s)
      : seed_(seed.value_or(0)) {
    sim::EnvConfig c;
    c.fs = fs;
    c.time_limit_s = time_limit_s;
    env_ = std::make_unique<sim::Env>(task, c);
  }

  py::tuple reset(std::optional<uint64_t> seed) {
    if (seed) {
      seed_ = *seed;
    } else if (started_) {
      ++seed_;
    }
    started_ = true;
    const sim::Observation obs = env_->reset(seed_);
    py::dict info;
    info["seed"] = seed_;
    return py::make_tuple(observation_dict(obs), info);
  }

  py::tuple step(const py::handle& action) {
    TRAJCAT_CHECK(started_, "sim: step() before reset()");
    auto a = py::array_t<float, py::array::c_style | py::array::forcecast>::ensure(action);
    TRAJCAT_CHECK(a && a.ndim() == 1 && a.shape(0) == sim::kActionDim,
                  "sim step: expected an action of {} numbers", sim::kActionDim);
    sim::Action act{};
    for (int k = 0; k < sim::kActionDim; ++k) {
      TRAJCAT_CHECK(std::isfinite(a.data()[k]), "sim step: action[{}] is {}", k, a.data()[k]);
      act[static_cast<size_t>(k)] = a.data()[k];
    }
    sim::StepResult r;
    {
      py::gil_scoped_release release;
      r = env_->step(act);
    }
    const bool terminated = r.info.success && r.done;
    const bool truncated = r.done && !terminated;
    return py::make_tuple(observation_dict(r.obs), r.reward, terminated, truncated,
                          info_dict(r.info));
  }

  py::array_t<uint8_t> render(int width, int height, const std::string& camera) {
    if (!renderer_ || renderer_->width() != width || renderer_->height() != height) {
      renderer_ = std::make_unique<sim::OffscreenRenderer>(env_->model(), width, height);
    }
    const sim::Image img =
        renderer_->render(env_->data(), camera.empty() ? env_->task().info().camera : camera);
    py::array_t<uint8_t> out({img.height, img.width, 3});
    std::copy(img.rgb.begin(), img.rgb.end(), out.mutable_data());
    return out;
  }

  int action_dim() const { return sim::kActionDim; }
  double fs() const { return env_->config().fs; }

 private:
  std::unique_ptr<sim::Env> env_;
  std::unique_ptr<sim::OffscreenRenderer> renderer_;
  uint64_t seed_ = 0;
  bool started_ = false;
};

}  // namespace

void register_sim(py::module_& root) {
  py::module_ m = root.def_submodule("sim", "MuJoCo tasks, Gymnasium-style");
  py::class_<PyEnv>(m, "Env", "A simulated task at a control rate (sim/env.h)")
      .def("reset", &PyEnv::reset, py::kw_only(), py::arg("seed") = py::none(),
           "→ (observation dict, info)")
      .def("step", &PyEnv::step, py::arg("action"),
           "action [7] in [-1, 1] → (observation, reward, terminated, truncated, info)")
      .def("render", &PyEnv::render, py::arg("width") = 640, py::arg("height") = 480,
           py::arg("camera") = "", "→ uint8 [height, width, 3] RGB")
      .def_property_readonly("action_dim", &PyEnv::action_dim)
      .def_property_readonly("fs", &PyEnv::fs);
  m.def(
      "make",
      [](const std::string& task, double fs, std::optional<uint64_t> seed, double time_limit_s) {
        return PyEnv(task, fs, seed, time_limit_s);
      },
      py::arg("task"), py::arg("fs") = 20.0, py::arg("seed") = py::none(),
      py::arg("time_limit_s") = 0.0, "A task (lift, stack, stack3, peg-insert, push, drawer)");
}

}  // namespace trajcat::python
