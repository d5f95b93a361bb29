#include <cmath>

#include "bindings.h"
#include "trajcat/core/error.h"

namespace trajcat::python {

py::array_t<float> to_numpy(const data::Array2f& a) {
  py::array_t<float> out({a.rows, a.cols});
  std::copy(a.values.begin(), a.values.end(), out.mutable_data());
  return out;
}

py::array_t<float> view_numpy(const data::Array2f& a, py::handle owner) {
  const auto f = static_cast<py::ssize_t>(sizeof(float));
  return py::array_t<float>({a.rows, a.cols}, {a.cols * f, f}, a.values.data(), owner);
}

data::Array2f array2f(const py::handle& value, const std::string& what) {
  py::array_t<float, py::array::c_style | py::array::forcecast> a;
  try {
    a = py::array_t<float, py::array::c_style | py::array::forcecast>::ensure(value);
  } catch (const py::error_already_set&) {
  }
  TRAJCAT_CHECK(a, "{}: expected a numeric array, got {}", what,
                std::string(py::str(py::type::of(value))));
  TRAJCAT_CHECK(a.ndim() == 2, "{}: expected a 2-D array [steps, dims], got {} dimensions", what,
                a.ndim());
  TRAJCAT_CHECK(a.shape(0) >= 1 && a.shape(1) >= 1, "{}: empty array [{}, {}]", what, a.shape(0),
                a.shape(1));
  data::Array2f out(a.shape(0), a.shape(1));
  const float* src = a.data();
  for (int64_t i = 0; i < out.rows * out.cols; ++i) {
    TRAJCAT_CHECK(std::isfinite(src[i]), "{}: row {} column {} is {}", what, i / out.cols,
                  i % out.cols, src[i]);
    out.values[static_cast<size_t>(i)] = src[i];
  }
  return out;
}

std::vector<double> vector_of_double(const py::handle& value, const std::string& what) {
  py::array_t<double, py::array::c_style | py::array::forcecast> a;
  try {
    a = py::array_t<double, py::array::c_style | py::array::forcecast>::ensure(value);
  } catch (const py::error_already_set&) {
  }
  TRAJCAT_CHECK(a && a.ndim() == 1, "{}: expected a 1-D sequence of numbers", what);
  std::vector<double> out(a.data(), a.data() + a.shape(0));
  for (size_t i = 0; i < out.size(); ++i) {
    TRAJCAT_CHECK(std::isfinite(out[i]), "{}[{}]: {} is not finite", what, i, out[i]);
  }
  return out;
}

}  // namespace trajcat::python
