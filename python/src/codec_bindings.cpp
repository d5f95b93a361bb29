// trajcat.codecs: every registered ActionCodec (create, fit, encode, decode, save, load).
#include <pybind11/stl.h>

#include <nlohmann/json.hpp>

#include "bindings.h"
#include "trajcat/codec/action_codec.h"
#include "trajcat/core/error.h"
#include "trajcat/data/chunk_sampler.h"

namespace trajcat::python {
namespace {

using Codec = codec::ActionCodec;

/// Python keyword options → the codec's JSON options (numbers, strings, bools, lists).
nlohmann::json options_of(const py::kwargs& kwargs) {
  const py::module_ json = py::module_::import("json");
  return nlohmann::json::parse(std::string(py::str(json.attr("dumps")(kwargs))));
}

py::object code_to_numpy(const codec::Code& c) {
  std::vector<py::ssize_t> shape(c.shape.begin(), c.shape.end());
  if (c.discrete()) {
    py::array_t<int32_t> out(shape);
    std::copy(c.tokens.begin(), c.tokens.end(), out.mutable_data());
    return std::move(out);
  }
  py::array_t<float> out(shape);
  std::copy(c.values.begin(), c.values.end(), out.mutable_data());
  return std::move(out);
}

codec::Code code_from_numpy(const Codec& codec, const py::handle& value) {
  codec::Code c;
  if (codec.discrete()) {
    auto a = py::array_t<int32_t, py::array::c_style | py::array::forcecast>::ensure(value);
    TRAJCAT_CHECK(a, "{} decode: expected an integer array of tokens", codec.name());
    c.shape.assign(a.shape(), a.shape() + a.ndim());
    c.tokens.assign(a.data(), a.data() + a.size());
  } else {
    auto a = py::array_t<float, py::array::c_style | py::array::forcecast>::ensure(value);
    TRAJCAT_CHECK(a, "{} decode: expected a numeric array", codec.name());
    c.shape.assign(a.shape(), a.shape() + a.ndim());
    c.values.assign(a.data(), a.data() + a.size());
  }
  return c;
}

void fit(Codec& codec, const data::Dataset& dataset, double window_s, uint64_t seed, int64_t steps,
         int64_t batch, bool quiet) {
  codec::FitOptions o;
  o.seed = seed;
  o.steps = steps;
  o.batch = batch;
  o.quiet = quiet;
  data::ChunkSpec spec;
  spec.window_s = window_s;
  py::gil_scoped_release release;
  data::ChunkSampler chunks(dataset, spec, seed);
  codec.fit(chunks, o);
}

}  // namespace

void register_codecs(py::module_& root) {
  py::module_ m = root.def_submodule("codecs", "Action codecs: raw, dct, bspline, fast, vq, cat");
  py::class_<Codec>(m, "Codec", "A fitted or unfitted action codec (codec/action_codec.h).")
      .def_property_readonly("name", &Codec::name)
      .def_property_readonly("label", &Codec::label)
      .def_property_readonly("discrete", &Codec::discrete)
      .def_property_readonly("fitted", &Codec::fitted)
      .def_property_readonly("options",
                             [](const Codec& c) {
                               return py::module_::import("json").attr("loads")(c.options().dump());
                             })
      .def("fit", &fit, py::arg("dataset"), py::arg("window_s") = 1.0, py::arg("seed") = 0,
           py::arg("steps") = 0, py::arg("batch") = 0, py::arg("quiet") = true,
           "Fits on every window of window_s seconds of the dataset (learned codecs train).")
      .def(
          "encode",
          [](const Codec& c, const py::handle& chunk, double fs) {
            const data::Array2f a = array2f(chunk, c.name() + " encode: chunk");
            codec::Code code;
            {
              py::gil_scoped_release release;
              code = c.encode(a, fs);
            }
            return code_to_numpy(code);
          },
          py::arg("chunk"), py::arg("fs"),
          "chunk [N, D] in data units at fs Hz → the code (float32, or int32 tokens)")
      .def(
          "decode",
          [](const Codec& c, const py::handle& code, double fs, int64_t n) {
            const codec::Code in = code_from_numpy(c, code);
            data::Array2f out;
            {
              py::gil_scoped_release release;
              out = c.decode(in, fs, n);
            }
            return to_numpy(out);
          },
          py::arg("code"), py::kw_only(), py::arg("fs"), py::arg("n"),
          "code → actions [n, D] at fs Hz")
      .def(
          "set_inference_options",
          [](Codec& c, const py::kwargs& options) { c.set_inference_options(options_of(options)); },
          "Changes options that do not alter the fitted state, e.g. cat's refine_steps / "
          "refine_lr; raises trajcat.Error on a key the codec does not take this way")
      .def("code_size", &Codec::code_size, py::arg("fs"), py::arg("n"))
      .def("save", &Codec::save, py::arg("path"), "Writes the fitted codec (atomic, checksummed)");
  m.def(
      "create",
      [](const std::string& name, const py::kwargs& options) {
        return codec::make_codec(name, options_of(options));
      },
      py::arg("name"),
      "An unfitted codec by registry name with its options, e.g. dct(coefficients=4)");
  m.def(
      "load",
      [](const std::string& path) {
        py::gil_scoped_release release;
        return codec::load_codec(path);
      },
      py::arg("path"), "Any codec file written by save() (verified)");
  m.def("names", &codec::codec_names, "Every registered codec name");
}

}  // namespace trajcat::python
