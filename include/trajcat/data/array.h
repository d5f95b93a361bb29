#pragma once
/// A dense row-major float32 matrix: the storage type of actions and observation streams.
/// Row t is time step t; columns are dimensions. No torch dependency, so the data layer stays
/// light to compile and usable from tools that never train a model.

#include <cstdint>
#include <vector>

#include "trajcat/core/internal_assert.h"

namespace trajcat::data {

struct Array2f {
  int64_t rows = 0;
  int64_t cols = 0;
  std::vector<float> values;  ///< rows * cols, row-major

  Array2f() = default;
  Array2f(int64_t rows_, int64_t cols_, float fill = 0.0f)
      : rows(rows_), cols(cols_), values(static_cast<size_t>(rows_ * cols_), fill) {}

  /// Element (r, c); r in [0, rows), c in [0, cols) (TRAJCAT_ASSERT, not checked in Release).
  float& at(int64_t r, int64_t c) {
    TRAJCAT_ASSERT(r >= 0 && r < rows && c >= 0 && c < cols);
    return values[static_cast<size_t>(r * cols + c)];
  }
  float at(int64_t r, int64_t c) const {
    TRAJCAT_ASSERT(r >= 0 && r < rows && c >= 0 && c < cols);
    return values[static_cast<size_t>(r * cols + c)];
  }
  /// Start of row r; r in [0, rows] (rows: the end of the buffer).
  float* row(int64_t r) {
    TRAJCAT_ASSERT(r >= 0 && r <= rows);
    return values.data() + r * cols;
  }
  const float* row(int64_t r) const {
    TRAJCAT_ASSERT(r >= 0 && r <= rows);
    return values.data() + r * cols;
  }
  bool empty() const { return rows == 0; }
};

}  // namespace trajcat::data
