#pragma once
/// A dense row-major float32 matrix: the storage type of actions and observation streams.
/// Row t is time step t; columns are dimensions. No torch dependency, so the data layer stays
/// light to compile and usable from tools that never train a model.

#include <cstdint>
#include <vector>

namespace trajcat::data {

struct Array2f {
  int64_t rows = 0;
  int64_t cols = 0;
  std::vector<float> values;  ///< rows * cols, row-major

  Array2f() = default;
  Array2f(int64_t rows_, int64_t cols_, float fill = 0.0f)
      : rows(rows_), cols(cols_), values(static_cast<size_t>(rows_ * cols_), fill) {}

  float& at(int64_t r, int64_t c) { return values[static_cast<size_t>(r * cols + c)]; }
  float at(int64_t r, int64_t c) const { return values[static_cast<size_t>(r * cols + c)]; }
  float* row(int64_t r) { return values.data() + r * cols; }
  const float* row(int64_t r) const { return values.data() + r * cols; }
  bool empty() const { return rows == 0; }
};

}  // namespace trajcat::data
