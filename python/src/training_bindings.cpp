// trajcat.train_tokenizer: `trajcat train-tokenizer` from Python, with a progress callback;
// Ctrl-C (KeyboardInterrupt) stops it cleanly with the checkpoint written at that step.
#include <optional>

#include <pybind11/functional.h>
#include <pybind11/stl.h>

#include <nlohmann/json.hpp>

#include "bindings.h"
#include "trajcat/codec/cat_trainer.h"
#include "trajcat/core/error.h"

namespace trajcat::python {
namespace {

/// Keyword options → CatTrainOptions fields (the CLI's flags, with underscores).
void set_option(codec::CatTrainOptions& o, const std::string& key, const py::handle& v) {
  if (key == "preset")
    o.preset = v.cast<std::string>();
  else if (key == "steps")
    o.steps = v.cast<int64_t>();
  else if (key == "batch")
    o.batch = v.cast<int64_t>();
  else if (key == "lr")
    o.lr = v.cast<double>();
  else if (key == "lr_min")
    o.lr_min = v.cast<double>();
  else if (key == "warmup")
    o.warmup = v.cast<int64_t>();
  else if (key == "window_s")
    o.window_s = v.cast<double>();
  else if (key == "chunk")
    o.chunk = v.cast<int64_t>();
  else if (key == "fs_mix")
    o.fs_mix = v.cast<std::vector<double>>();
  else if (key == "fs_range") {
    const auto r = v.cast<std::pair<double, double>>();
    o.fs_range_low = r.first;
    o.fs_range_high = r.second;
  } else if (key == "fs_range_per_batch")
    o.fs_range_per_batch = v.cast<bool>();
  else if (key == "val_fs")
    o.val_fs = v.cast<std::vector<double>>();
  else if (key == "init")
    o.init = v.cast<std::string>();
  else if (key == "fs")
    o.input_fs = v.cast<double>();
  else if (key == "episodes")
    o.episodes = v.cast<std::string>();
  else if (key == "val_episodes")
    o.val_episodes = v.cast<std::string>();
  else if (key == "val_data")
    o.val_data = v.cast<std::vector<std::string>>();
  else if (key == "augment_shift")
    o.augment_shift = v.cast<double>();
  else if (key == "augment_scale")
    o.augment_scale = v.cast<double>();
  else if (key == "augment_rotate")
    o.augment_rotate = v.cast<double>();
  else if (key == "ema")
    o.ema = v.cast<double>();
  else if (key == "delta_units")
    o.delta_units = v.cast<std::string>();
  else if (key == "balance")
    o.balance = v.cast<std::string>();
  else if (key == "seed")
    o.seed = v.cast<uint64_t>();
  else if (key == "threads")
    o.threads = v.cast<int>();
  else if (key == "resume")
    o.resume = v.cast<bool>();
  else if (key == "checkpoint_every")
    o.checkpoint_every = v.cast<int64_t>();
  else if (key == "val_every")
    o.val_every = v.cast<int64_t>();
  else if (key == "quiet")
    o.quiet = v.cast<bool>();
  else if (key == "set") {
    o.config_overrides =
        nlohmann::json::parse(std::string(py::str(py::module_::import("json").attr("dumps")(v))));
  } else {
    fail("train_tokenizer: unknown option '{}'", key);
  }
}

py::dict train(const std::vector<std::string>& data, const std::string& out,
               const py::object& progress, const py::kwargs& options) {
  codec::CatTrainOptions o;
  o.data = data;
  o.out = out;
  o.quiet = true;
  for (const auto& [key, value] : options) set_option(o, py::str(key), value);
  // A Ctrl-C or an exception of the callback stops the run at that step (checkpoint written)
  // and is raised once train_cat has returned.
  std::optional<py::error_already_set> pending;
  o.on_step = [&](int64_t step, const nlohmann::json& record) {
    py::gil_scoped_acquire gil;
    try {
      if (PyErr_CheckSignals() != 0) throw py::error_already_set();
      if (progress.is_none()) return true;
      const py::object keep_going =
          progress(step, py::module_::import("json").attr("loads")(record.dump()));
      return keep_going.is_none() || keep_going.cast<bool>();
    } catch (py::error_already_set& e) {
      pending.emplace(std::move(e));
      return false;
    }
  };
  codec::CatTrainResult r;
  {
    py::gil_scoped_release release;
    r = codec::train_cat(o);
  }
  if (pending) throw std::move(*pending);
  py::dict result;
  result["step"] = r.step;
  result["wall_s"] = r.wall_s;
  result["metrics_path"] = r.metrics_path;
  result["checkpoint"] = out;
  result["last_validation"] = py::module_::import("json").attr("loads")(r.last_validation.dump());
  return result;
}

}  // namespace

void register_training(py::module_& m) {
  m.def("train_tokenizer", &train, py::arg("data"), py::arg("out"), py::kw_only(),
        py::arg("progress") = py::none(),
        R"(Trains a CAT tokenizer as `trajcat train-tokenizer` does (same defaults and options,
with underscores: steps, batch, lr, preset, episodes, val_episodes, fs_mix, fs_range=(lo, hi),
augment_scale, augment_rotate, ema, delta_units, balance ("none" or "files"), seed, threads,
resume, ...; set={...} for model fields).

progress(step, record) is called after every step with the metrics record; returning False
stops the run. Ctrl-C stops it too: the checkpoint is written at that step (resume=True
continues) and KeyboardInterrupt is raised. Returns {step, wall_s, checkpoint, metrics_path,
last_validation}.)");
}

}  // namespace trajcat::python
