// trajcat._core: the C++ library from Python (docs/python.md). trajcat::Error becomes
// trajcat.Error, a ValueError, with the same message.
#include "bindings.h"
#include "trajcat/core/error.h"

PYBIND11_MODULE(_core, m) {
  namespace py = pybind11;
  m.doc() = "trajcat's C++ library: datasets, codecs, the CAT tokenizer, policies, simulator";
  py::register_exception<trajcat::Error>(m, "Error", PyExc_ValueError);
  trajcat::python::register_data(m);
  trajcat::python::register_codecs(m);
  trajcat::python::register_tokenizer(m);
  trajcat::python::register_policy(m);
  trajcat::python::register_sim(m);
  trajcat::python::register_training(m);
}
