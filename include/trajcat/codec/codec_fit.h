#pragma once
/// Fitting one codec on dataset files, the library side of `trajcat fit-codec`: every file
/// loaded at its recorded rate (actions only), the episodes pooled, windows of `window_s`
/// seconds, ActionCodec::fit with `fit`, then ActionCodec::save to `out` (atomic,
/// checksummed). A policy trained with `--repr fast|vq|codec --codec out` reads that file.
///
///   auto fast = codec::fit_codec_on_files("fast", {}, {"lift.hdf5", "stack.hdf5"}, {}, 1.0,
///                                         "fast.codec");
///
/// Throws trajcat::Error for an unknown codec or option (make_codec), an unreadable file, files
/// of different action dimensions (both named), a window that no episode fills, or a failed
/// fit.
#include <memory>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "trajcat/codec/action_codec.h"

namespace trajcat::codec {

std::unique_ptr<ActionCodec> fit_codec_on_files(const std::string& name,
                                                const nlohmann::json& options,
                                                const std::vector<std::string>& files,
                                                const FitOptions& fit, double window_s,
                                                const std::string& out);

}  // namespace trajcat::codec
