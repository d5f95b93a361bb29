// The two libhdf5 1.10 segfaults of issue 17, rebuilt here, and the isolated reader that turns
// them into errors naming the file (robomimic_hdf5.h: read_hdf5 reads in a child process).

#include <gtest/gtest.h>

#include <cstdio>
#include <filesystem>
#include <string>

#include "support/test_support.h"
#include "trajcat/core/atomic_file.h"
#include "trajcat/core/error.h"
#include "trajcat/core/isolated_call.h"
#include "trajcat/data/dataset_io.h"
#include "trajcat/data/robomimic_hdf5.h"

extern "C" const char* __lsan_default_suppressions() { return "leak:libhdf5"; }

namespace trajcat::data {
namespace {

using testing::ScratchDir;

std::string overwrite_ff(std::string bytes, size_t at, size_t count) {
  for (size_t i = at; i < at + count && i < bytes.size(); ++i) bytes[i] = '\xff';
  return bytes;
}

/// What the unprotected reader does with `path` (run in a throwaway child so a crash is seen).
IsolatedOutcome in_process_outcome(const std::string& path, double fs) {
  return run_isolated_outcome(
      [&] {
        LoadOptions o;
        o.fs = fs;
        return std::to_string(read_hdf5_in_process(path, o).episodes.size());
      },
      kDefaultMaxBytes, /*timeout_s=*/5.0);
}

const char* kind_name(IsolatedOutcome::Kind k) {
  switch (k) {
    case IsolatedOutcome::Kind::kValue:
      return "read";
    case IsolatedOutcome::Kind::kError:
      return "error";
    case IsolatedOutcome::Kind::kSignal:
      return "crash";
    default:
      return "other";
  }
}

/// load_dataset must throw a trajcat::Error that names the file: never crash.
std::string load_error(const std::string& path, double fs) {
  LoadOptions o;
  o.fs = fs;
  try {
    load_dataset(path, o);
  } catch (const Error& e) {
    return e.what();
  }
  return "";
}

TEST(Hdf5IsolationTest, CorruptSymbolTableOfTheRobosuiteLiftFile) {
  TRAJCAT_REQUIRE_SHARED_DATA();
  ScratchDir dir;
  const std::string path = dir.file("lift-corrupt.hdf5");
  const std::string original = read_file(testing::shared_data("robosuite-demos/lift/demo.hdf5"));
  write_file_atomic(path, overwrite_ff(original, 118, 62));

  IsolatedOutcome raw = in_process_outcome(path, 20.0);
  std::printf("in-process libhdf5 on the corrupt lift file: %s (signal %d)\n", kind_name(raw.kind),
              raw.kind == IsolatedOutcome::Kind::kSignal ? raw.code : 0);
  EXPECT_NE(raw.kind, IsolatedOutcome::Kind::kValue);

  const std::string e = load_error(path, 20.0);
  ASSERT_FALSE(e.empty()) << "the corrupt file loaded";
  EXPECT_NE(e.find(path), std::string::npos) << e;
  EXPECT_LT(e.size(), 300u) << e;
}

/// Offset of the global heap collection ("GCOL") that holds `marker` (a variable-length
/// string attribute's bytes live in such a collection), or npos.
size_t heap_holding(const std::string& bytes, const std::string& marker) {
  const size_t at = bytes.find(marker);
  if (at == std::string::npos) return at;
  return bytes.rfind("GCOL", at);
}

TEST(Hdf5IsolationTest, CorruptHeapBehindAVariableLengthStringAttribute) {
  ScratchDir dir;
  Dataset ds;
  Episode e;
  e.actions = Array2f(5, 2, 0.25f);
  e.fs = 20.0;
  e.task = "MARKER-task-string-of-the-demo";
  e.source = "made-by-the-test";
  ds.episodes.push_back(e);
  const std::string clean = dir.file("clean.hdf5");
  write_robomimic_hdf5(ds, clean);
  const std::string bytes = read_file(clean);
  const size_t heap = heap_holding(bytes, e.task);
  ASSERT_NE(heap, std::string::npos) << "no global heap before the task string";

  // 59 bytes of 0xFF from the last bytes of the heap object's size field over the string and
  // the objects after it (the shape of issue 17's mutant): H5Aread segfaults in libhdf5 1.10.8.
  const size_t string_at = bytes.find(e.task);
  ASSERT_GT(string_at, heap + 16);
  const std::string path = dir.file("heap-corrupt.hdf5");
  write_file_atomic(path, overwrite_ff(bytes, string_at - 4, 59));
  IsolatedOutcome raw = in_process_outcome(path, 0.0);
  std::printf("in-process libhdf5 on the corrupt heap: %s (signal %d)\n", kind_name(raw.kind),
              raw.kind == IsolatedOutcome::Kind::kSignal ? raw.code : 0);
  EXPECT_NE(raw.kind, IsolatedOutcome::Kind::kValue);

  const std::string error = load_error(path, 0.0);
  ASSERT_FALSE(error.empty()) << "the corrupt file loaded";
  EXPECT_NE(error.find(path), std::string::npos) << error;
  EXPECT_LT(error.size(), 300u) << error;
}

TEST(Hdf5IsolationTest, IsolatedReadGivesTheSameDatasetAsInProcess) {
  TRAJCAT_REQUIRE_SHARED_DATA();
  LoadOptions o;
  o.fs = 20.0;
  const std::string path = testing::shared_data("robosuite-demos/lift/demo.hdf5");
  Dataset a = read_hdf5(path, o), b = read_hdf5_in_process(path, o);
  ASSERT_EQ(a.episodes.size(), b.episodes.size());
  EXPECT_EQ(a.format, b.format);
  for (size_t i = 0; i < a.episodes.size(); ++i) {
    EXPECT_EQ(a.episodes[i].actions.values, b.episodes[i].actions.values);
    EXPECT_EQ(a.episodes[i].observations.size(), b.episodes[i].observations.size());
    EXPECT_EQ(a.episodes[i].metadata, b.episodes[i].metadata);
    EXPECT_EQ(a.episodes[i].fs, b.episodes[i].fs);
  }
}

}  // namespace
}  // namespace trajcat::data
