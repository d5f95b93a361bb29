#pragma once
/// Seed inputs for the fuzz targets (fuzz/targets.h): small synthetic files of every layout
/// each reader supports, plus, when the shared data is present, small pieces of the real
/// datasets (a G1 parquet episode, its metadata, the robosuite wipe file, one PushT zarr
/// chunk). Generated at run time, never committed (the shared data is not ours to copy).

#include <string>
#include <vector>

namespace trajcat::fuzz {

/// Seeds for the target named `target` ("parquet", "hdf5", ...). `shared_data` is the
/// ../shared/data directory or "" (synthetic seeds only).
std::vector<std::string> make_seeds(const std::string& target, const std::string& shared_data);

}  // namespace trajcat::fuzz
