#pragma once
/// diffusion-policy replay buffers stored as zarr v2:
///   <root>/.zgroup, meta/episode_ends (int64 [E], exclusive cumulative ends),
///   data/action [N, D] and any other data/* arrays [N, ...] (observation streams),
///   chunks compressed with blosc (any inner codec libblosc supports), zlib, gzip, zstd, or none.
/// The rate is not recorded in these stores: LoadOptions::fs (PushT: 10 Hz) or, when absent,
/// the root .zattrs key "fs" if present.

#include <string>

#include "trajcat/data/dataset_io.h"

namespace trajcat::data {

Dataset read_zarr(const std::string& dir, const LoadOptions& options);

}  // namespace trajcat::data
