// trajcat.load_dataset, Dataset, Episode, resample: the data layer on numpy (views, no copy).
#include <pybind11/stl.h>

#include "bindings.h"
#include "trajcat/core/error.h"
#include "trajcat/data/dataset_io.h"
#include "trajcat/data/episode.h"
#include "trajcat/data/episode_selection.h"
#include "trajcat/data/normalizer.h"
#include "trajcat/data/resample.h"

namespace trajcat::python {
namespace {

/// Action kinds as the CLI's --action-kinds spells them: a list of names, one per dimension.
std::vector<data::ActionKind> kinds_of(const std::vector<std::string>& names, int64_t dim) {
  TRAJCAT_CHECK(static_cast<int64_t>(names.size()) == dim,
                "action_kinds: {} kinds for {} action dimensions", names.size(), dim);
  std::vector<data::ActionKind> kinds;
  for (const std::string& n : names) kinds.push_back(data::parse_action_kind(n));
  return kinds;
}

data::Dataset load(const std::string& path, std::optional<double> fs,
                   std::optional<std::string> episodes,
                   std::optional<std::vector<std::string>> action_kinds, bool observations,
                   std::optional<std::string> action_key) {
  data::LoadOptions o;
  if (fs) o.fs = *fs;
  if (episodes) o.episodes = data::EpisodeSelection::parse(*episodes);
  o.load_observations = observations;
  if (action_key) o.action_key = *action_key;
  data::Dataset ds;
  {
    py::gil_scoped_release release;
    ds = data::load_dataset(path, o);
  }
  if (action_kinds) {
    const auto kinds = kinds_of(*action_kinds, ds.action_dim());
    for (auto& e : ds.episodes) e.action_kinds = kinds;
  }
  return ds;
}

py::dict observations_of(const data::Episode& e, py::handle owner) {
  py::dict out;
  for (const auto& [name, values] : e.observations) out[py::str(name)] = view_numpy(values, owner);
  return out;
}

/// Camera streams as uint8 [T, H, W, C] views kept alive by the episode.
py::dict images_of(const data::Episode& e, py::handle owner) {
  py::dict out;
  for (const auto& [name, s] : e.images) {
    const std::vector<py::ssize_t> shape = {s.frames, s.height, s.width, s.channels};
    const std::vector<py::ssize_t> strides = {s.frame_bytes(), s.width * s.channels, s.channels, 1};
    out[py::str(name)] = py::array_t<uint8_t>(shape, strides, s.pixels.data(), owner);
  }
  return out;
}

std::vector<std::string> kind_names(const data::Episode& e) {
  std::vector<std::string> out;
  for (int64_t d = 0; d < e.action_dim(); ++d) out.push_back(data::to_string(e.kind(d)));
  return out;
}

void register_episode(py::module_& m) {
  py::class_<data::Episode>(m, "Episode", "One demonstration (actions [T, D] at fs Hz).")
      .def_property_readonly(
          "actions",
          [](py::object self) { return view_numpy(self.cast<data::Episode&>().actions, self); },
          "float32 [T, D] actions in data units (a view: no copy)")
      .def_property_readonly(
          "observations",
          [](py::object self) { return observations_of(self.cast<data::Episode&>(), self); },
          "dict name → float32 [T, k] (views)")
      .def_property_readonly(
          "images", [](py::object self) { return images_of(self.cast<data::Episode&>(), self); },
          "dict camera stream → uint8 [T, H, W, C] frames (views), e.g. agentview_image")
      .def_readonly("fs", &data::Episode::fs, "control rate (Hz)")
      .def_property_readonly(
          "timestamps",
          [](const data::Episode& e) -> py::object {
            if (e.timestamps.empty()) return py::none();
            return py::array_t<double>(static_cast<py::ssize_t>(e.timestamps.size()),
                                       e.timestamps.data());
          },
          "float64 [T] seconds of an irregular log, or None (step t at t / fs)")
      .def_property_readonly("action_kinds", &kind_names,
                             "per dimension: 'absolute', 'delta' or 'gripper'")
      .def_readonly("action_names", &data::Episode::action_names)
      .def_readonly("task", &data::Episode::task)
      .def_readonly("source", &data::Episode::source)
      .def_readonly("index", &data::Episode::index)
      .def_property_readonly("num_frames", &data::Episode::num_frames)
      .def_property_readonly("action_dim", &data::Episode::action_dim)
      .def_property_readonly("duration_s", &data::Episode::duration_s)
      .def("__repr__", [](const data::Episode& e) {
        return fmt::format("<trajcat.Episode {} frames × {} at {:g} Hz, {}>", e.num_frames(),
                           e.action_dim(), e.fs, e.where());
      });
}

void register_dataset(py::module_& m) {
  py::class_<data::Dataset>(m, "Dataset", "Episodes read from one source.")
      .def("__len__", [](const data::Dataset& d) { return d.episodes.size(); })
      .def(
          "__getitem__",
          [](data::Dataset& d, int64_t i) -> data::Episode& {
            const int64_t n = static_cast<int64_t>(d.episodes.size());
            if (i < 0) i += n;
            if (i < 0 || i >= n) throw py::index_error(fmt::format("episode {} of {}", i, n));
            return d.episodes[static_cast<size_t>(i)];
          },
          py::return_value_policy::reference_internal)
      .def_property_readonly("episodes",
                             [](py::object self) {
                               py::list out;
                               const auto& d = self.cast<data::Dataset&>();
                               for (size_t i = 0; i < d.episodes.size(); ++i) {
                                 out.append(self.attr("__getitem__")(i));
                               }
                               return out;
                             })
      .def_readonly("format", &data::Dataset::format)
      .def_readonly("source", &data::Dataset::source)
      .def_property_readonly("num_frames", &data::Dataset::num_frames)
      .def_property_readonly("action_dim", &data::Dataset::action_dim)
      .def_property_readonly("rates", &data::Dataset::rates)
      .def("__repr__", [](const data::Dataset& d) {
        return fmt::format("<trajcat.Dataset {} episodes, {} frames, {} from {}>",
                           d.episodes.size(), d.num_frames(), d.format, d.source);
      });
}

/// values [rows, D] normalized or denormalized into a new array.
py::array_t<float> apply(const data::Normalizer& n, const py::handle& values, bool forward) {
  data::Array2f a = array2f(values, forward ? "Normalizer.normalize" : "Normalizer.denormalize");
  TRAJCAT_CHECK(a.cols == n.dim(), "Normalizer: values have {} columns, the statistics {}", a.cols,
                n.dim());
  forward ? n.normalize(a) : n.denormalize(a);
  return to_numpy(a);
}

void register_normalizer(py::module_& m) {
  py::class_<data::Normalizer>(m, "Normalizer",
                               "Per-dimension quantile (q01/q99 → ±1, unclipped) or mean/std "
                               "scaling of actions (data/normalizer.h)")
      .def_static(
          "fit",
          [](const data::Dataset& d, const std::string& mode, double low, double high) {
            data::NormalizerOptions o;
            o.mode = data::parse_norm_mode(mode);
            o.low_quantile = low;
            o.high_quantile = high;
            py::gil_scoped_release release;
            return data::Normalizer::fit(d, o);
          },
          py::arg("dataset"), py::arg("mode") = "quantile", py::arg("low_quantile") = 0.01,
          py::arg("high_quantile") = 0.99, "Statistics of every action of the dataset")
      .def(
          "normalize",
          [](const data::Normalizer& n, const py::handle& v) { return apply(n, v, true); },
          py::arg("values"), "[rows, D] data units → normalized (a new array)")
      .def(
          "denormalize",
          [](const data::Normalizer& n, const py::handle& v) { return apply(n, v, false); },
          py::arg("values"), "[rows, D] normalized → data units (a new array)")
      .def("save", &data::Normalizer::save, py::arg("path"))
      .def_static("load", &data::Normalizer::load, py::arg("path"))
      .def_property_readonly("dim", &data::Normalizer::dim);
}

}  // namespace

void register_data(py::module_& m) {
  register_episode(m);
  register_dataset(m);
  register_normalizer(m);
  m.def("load_dataset", &load, py::arg("path"), py::arg("fs") = py::none(),
        py::arg("episodes") = py::none(), py::arg("action_kinds") = py::none(),
        py::arg("observations") = true, py::arg("action_key") = py::none(),
        R"(Reads a dataset (LeRobot v2.1/v3.0, robomimic/MimicGen HDF5, zarr, CSV), validated.

fs: rate (Hz) for sources that record none; episodes: "0-89" or "0,3,7-9"; action_kinds:
one of 'absolute', 'delta', 'gripper' per action dimension. Raises trajcat.Error naming the
file, episode and field on bad input.)");
  m.def(
      "resample",
      [](const data::Episode& e, double fs) {
        py::gil_scoped_release release;
        return data::resample(e, fs);
      },
      py::arg("episode"), py::arg("fs"),
      "The episode at another rate (delta dims integrate, gripper holds; docs/data-transforms.md)");
  m.def(
      "resample",
      [](const data::Dataset& d, double fs) {
        py::gil_scoped_release release;
        return data::resample(d, fs);
      },
      py::arg("dataset"), py::arg("fs"));
}

}  // namespace trajcat::python
