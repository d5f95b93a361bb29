// trajcat.Policy: a trained flow-matching policy's act / act_at on numpy observations.
#include <pybind11/stl.h>

#include "bindings.h"
#include "trajcat/core/error.h"
#include "trajcat/policy/policy.h"

namespace trajcat::python {
namespace {

/// {name: array-like} → the policy's observation map, each stream flattened to float32.
policy::ObservationMap observation_of(const py::dict& obs) {
  policy::ObservationMap out;
  for (const auto& [key, value] : obs) {
    const std::string name = py::str(key);
    auto a = py::array_t<float, py::array::c_style | py::array::forcecast>::ensure(value);
    TRAJCAT_CHECK(a, "observation '{}': expected numbers", name);
    out[name].assign(a.data(), a.data() + a.size());
  }
  return out;
}

}  // namespace

void register_policy(py::module_& m) {
  py::class_<policy::Policy>(m, "Policy", "A trained policy (policy/policy.h).")
      .def_static(
          "load",
          [](const std::string& path, uint64_t seed) {
            py::gil_scoped_release release;
            return policy::Policy::load(path, seed);
          },
          py::arg("path"), py::arg("seed") = 0, "Loads and verifies a `trajcat train-policy` file")
      .def(
          "act",
          [](policy::Policy& p, const py::dict& obs, double fs, const std::string& task) {
            const policy::ObservationMap o = observation_of(obs);
            data::Array2f chunk;
            {
              py::gil_scoped_release release;
              chunk = p.act(o, fs, task);
            }
            return to_numpy(chunk);
          },
          py::arg("observation"), py::arg("fs"), py::arg("task") = "",
          "The chunk [N, D] for the window starting now at control rate fs (Hz)")
      .def(
          "act_at",
          [](policy::Policy& p, const py::dict& obs, double fs, const py::handle& times,
             const std::string& task) {
            const policy::ObservationMap o = observation_of(obs);
            const std::vector<double> t = vector_of_double(times, "Policy.act_at: times");
            data::Array2f chunk;
            {
              py::gil_scoped_release release;
              chunk = p.act_at(o, fs, t, task);
            }
            return to_numpy(chunk);
          },
          py::arg("observation"), py::arg("fs"), py::arg("times"), py::arg("task") = "",
          "The same prediction at `times` seconds after the observation: [len(times), D]")
      .def("reseed", &policy::Policy::reseed, py::arg("seed"))
      .def("steps_for", &policy::Policy::steps_for, py::arg("fs"))
      .def_property_readonly("representation",
                             [](const policy::Policy& p) { return p.config().representation; })
      .def_property(
          "constrained_decoding",
          [](const policy::Policy& p) { return p.config().constrained_decoding; },
          &policy::Policy::set_constrained_decoding,
          "fast / vq: generate only well-formed token streams (as `eval --constrained-decoding`); "
          "setting it on a flow policy raises trajcat.Error")
      .def_property_readonly("action_dim",
                             [](const policy::Policy& p) { return p.config().action_dim; })
      .def_property_readonly("window_s",
                             [](const policy::Policy& p) { return p.config().window_s; })
      .def_property_readonly("tasks", [](const policy::Policy& p) { return p.config().tasks; })
      .def_property_readonly("observation_streams", [](const policy::Policy& p) {
        py::dict out;
        for (const auto& s : p.config().obs) out[py::str(s.name)] = s.dim;
        return out;
      });
}

}  // namespace trajcat::python
