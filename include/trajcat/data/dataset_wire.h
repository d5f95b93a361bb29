#pragma once
/// A flat binary form of a Dataset, used to ship a dataset read in an isolated child process
/// (core/isolated_call.h) back to the parent. Not a file format: no versioning across builds.
///
/// Layout (all integers little-endian, strings and arrays length-prefixed with a u64):
///   magic "TCDS2\0\0\0", format, source, episode count, then per episode: fs (f64), index
///   (i64), task, source, actions (rows i64, cols i64, rows·cols f32), action kinds (u8 each),
///   action names, observations (name + matrix each), metadata (key + value each),
///   timestamps (count + f64 seconds each; empty when the episode has none).
/// decode_dataset checks every length against the bytes that remain before allocating, so a
/// truncated or hostile buffer is a trajcat::Error, never an overrun or a huge allocation.

#include <string>
#include <string_view>

#include "trajcat/data/episode.h"

namespace trajcat::data {

std::string encode_dataset(const Dataset& dataset);
/// Throws trajcat::Error naming `what` when the bytes are not a complete encoded dataset.
Dataset decode_dataset(std::string_view bytes, const std::string& what);

}  // namespace trajcat::data
