#pragma once
// Shared helpers of the trajcat Python module (python/src/*.cpp): numpy views and copies of
// trajcat arrays, strict input conversion (dtype, shape, contiguity, NaN named in the error),
// and the registration function of each part of the module.
#include <cstdint>
#include <string>
#include <vector>

#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>

#include "trajcat/data/array.h"

namespace trajcat::python {

namespace py = pybind11;

/// A float32 [rows, cols] numpy array that copies `a`.
py::array_t<float> to_numpy(const data::Array2f& a);
/// A float32 [rows, cols] numpy view of `a`, kept alive by `owner` (no copy).
py::array_t<float> view_numpy(const data::Array2f& a, py::handle owner);
/// A 2-D float array-like (any numeric dtype, any strides) as an Array2f. Throws trajcat::Error
/// naming `what` for another rank, an empty array or a NaN/Inf (first bad row and column).
data::Array2f array2f(const py::handle& value, const std::string& what);
/// A 1-D float sequence as doubles; throws trajcat::Error naming `what` for NaN/Inf.
std::vector<double> vector_of_double(const py::handle& value, const std::string& what);

void register_data(py::module_& m);
void register_codecs(py::module_& m);
void register_tokenizer(py::module_& m);
void register_policy(py::module_& m);
void register_sim(py::module_& m);
void register_training(py::module_& m);

}  // namespace trajcat::python
