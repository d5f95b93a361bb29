#pragma once
// Rows [begin, end) of an Array2f as a new array: shared by the readers that cut one recorded
// stream into episodes (LeRobot, zarr) and by data::slice_frames. Callers check the bounds
// against the data first (a user's error is theirs to report); here they are an invariant.
#include <cstdint>
#include <utility>

#include "trajcat/core/internal_assert.h"
#include "trajcat/data/array.h"

namespace trajcat::data::detail {

inline Array2f slice_rows(const Array2f& a, int64_t begin, int64_t end) {
  TRAJCAT_ASSERT(begin >= 0 && begin <= end && end <= a.rows);
  Array2f out;
  out.rows = end - begin;
  out.cols = a.cols;
  out.values.assign(a.values.begin() + begin * a.cols, a.values.begin() + end * a.cols);
  return out;
}

/// The same, moving `a` out instead of copying when the rows are all of it (a data file that
/// holds one episode); `a` is then empty.
inline Array2f take_rows(Array2f& a, int64_t begin, int64_t end) {
  if (begin == 0 && end == a.rows) return std::move(a);
  return slice_rows(a, begin, end);
}

}  // namespace trajcat::data::detail
