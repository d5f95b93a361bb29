#include <cstdlib>
#include <utility>

#include "fuzz/targets.h"
#include "trajcat/core/error.h"
#include "trajcat/core/isolated_worker.h"
#include "trajcat/data/dataset_wire.h"
#include "trajcat/data/robomimic_hdf5.h"

namespace trajcat::fuzz {

/// The product's HDF5 path with one difference: the isolated reader process is reused from input
/// to input (core/isolated_worker.h) instead of forked per file, so a sanitized fuzzer reaches
/// millions of executions (a fork costs ~40 ms under ASan on a VM: 20 per second). The child runs
/// the product's reader (read_hdf5_in_process → encode_dataset); the parent decodes the reply
/// with decode_dataset and turns every outcome into an error as read_hdf5 does. A crash, abort or
/// endless loop of libhdf5 kills only the worker, which the next input replaces.
int hdf5_worker(const uint8_t* data, size_t size) {
  static IsolatedWorker worker([](const std::string& path) {
    data::LoadOptions o;
    o.fs = 20.0;
    return data::encode_dataset(data::read_hdf5_in_process(path, o));
  });
  const std::string path = scratch_dir() + "/fuzz-worker.hdf5";
  write_bytes(path, std::string(reinterpret_cast<const char*>(data), size));
  try {
    // A valid file of the seed sizes reads in about 5 ms under ASan; libhdf5's endless loops on
    // corrupt ones (a corrupt global heap is walked object by object) are cut after kHangS.
    constexpr double kHangS = 0.1;
    IsolatedOutcome outcome = worker.call(path, kHangS);
    // Such an input is kept out of the corpus (libFuzzer's -1): its timeout path is new coverage,
    // so it would enter it, and its mutants loop too. A corpus that breeds them spends most of
    // the run waiting for the limit: 38 executions per second with a 0.3 s limit and looping
    // inputs kept, about 130 with this. The timeout path is tested in isolated_worker_test.
    if (outcome.kind == IsolatedOutcome::Kind::kTimeout) return -1;
    const std::string bytes = value_or_throw(std::move(outcome), "'fuzz.hdf5'", "libhdf5", kHangS);
    (void)data::decode_dataset(bytes, "'fuzz.hdf5' (isolated HDF5 reader)");
  } catch (const Error&) {
  }
  return 0;
}

}  // namespace trajcat::fuzz
