#pragma once
/// In-process fuzz targets, one per reader of untrusted bytes. Each takes arbitrary bytes and
/// must return normally, 0 or -1 (libFuzzer's "keep this input out of the corpus"): a
/// trajcat::Error is the expected answer to bad input; a crash, a sanitizer report, a leak, an
/// uncaught exception or a hang is a finding.
///
/// The same functions are built twice: into libFuzzer executables (fuzz/CMakeLists.txt, clang
/// with -fsanitize=fuzzer,address; bench/fuzz.sh runs them) and into the unit suite's corpus
/// replay (tests/fuzz/corpus_replay_test.cpp, any compiler).

#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

namespace trajcat::fuzz {

using Target = int (*)(const uint8_t* data, size_t size);

int parquet(const uint8_t* data, size_t size);       ///< ParquetFile::from_buffer + every column
int lerobot_meta(const uint8_t* data, size_t size);  ///< info.json / episodes / tasks (split)
int hdf5(const uint8_t* data, size_t size);          ///< read_hdf5 (isolated) on the bytes
int hdf5_worker(const uint8_t* data, size_t size);   ///< the same in a reused reader process
int zarr(const uint8_t* data, size_t size);          ///< .zarray + one chunk, read whole
int csv(const uint8_t* data, size_t size);           ///< read_csv on the bytes
int checkpoint(const uint8_t* data, size_t size);    ///< CheckpointReader::from_bytes
int dataset_wire(const uint8_t* data, size_t size);  ///< decode_dataset (isolated-read replies)

struct TargetInfo {
  const char* name;
  Target run;
};
/// Every target, in a fixed order.
const std::vector<TargetInfo>& all_targets();

/// Inputs made of several files are split at this separator line (lerobot_meta, zarr).
constexpr const char* kSeparator = "\n--trajcat-fuzz-split--\n";
std::vector<std::string> split_input(const uint8_t* data, size_t size, size_t parts);

/// A private scratch directory for targets that need real files (/dev/shm when present),
/// created once per process and removed at exit.
const std::string& scratch_dir();
void write_bytes(const std::string& path, const std::string& bytes);

}  // namespace trajcat::fuzz
