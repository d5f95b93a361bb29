#pragma once
/// One check every command runs on each output path before doing any work, so that no command
/// ever destroys its own input or an unrelated file by a slip of the command line:
///
///   check_output({"--out", out, FileKind::kCheckpoint}, {data_a, data_b}, overwrite);
///
/// Refused (trajcat::Error, one line naming the flag and both paths):
///   - the output is one of the inputs: same file after resolving symlinks, "./x" vs "x",
///     "../dir/x" and hard links (std::filesystem::equivalent), or, for a path that does not
///     exist yet, the same weakly-canonical path;
///   - the output is an existing directory (for a file output), or its directory is missing;
///   - the output exists and holds another kind of file than the command writes (an HDF5
///     dataset, a trajcat checkpoint, JSON, PNG, MP4) unless `overwrite` (--overwrite) is set.
///     A file of the same kind is replaced (rerunning a command), as is an empty file.
///     Symlinks are followed: writing through a link replaces the link with the new file.
/// In-place work is explicit: train --resume reads and rewrites its own --out, which is not an
/// input in this sense.

#include <string>
#include <vector>

namespace trajcat {

enum class FileKind {
  kHdf5,        ///< an HDF5 file (a robomimic dataset)
  kCheckpoint,  ///< a trajcat checkpoint container (core/checkpoint_file.h)
  kJson,        ///< JSON or JSON lines
  kCsv,         ///< text in a file named *.csv (a CSV dataset, decoded actions)
  kText,        ///< other text (markdown, logs)
  kPng,
  kMp4,
  kOther,  ///< binary, unknown
};

const char* to_string(FileKind kind);
/// What an existing file looks like from its first bytes (and, for text, its extension).
FileKind sniff_file_kind(const std::string& path);

struct OutputPath {
  std::string flag;  ///< "--out", "output", "--json": named in the message
  std::string path;
  FileKind kind;  ///< what the command writes there
};

/// Throws trajcat::Error when `output` may not be written (see above). Empty paths are not
/// checked (an optional output not given).
void check_output(const OutputPath& output, const std::vector<std::string>& inputs, bool overwrite);

/// For an output directory a command creates or fills (bench-codecs --out, eval --render):
/// refused when it is an existing non-directory file or is one of the inputs.
void check_output_directory(const std::string& flag, const std::string& dir,
                            const std::vector<std::string>& inputs);

/// True when `a` and `b` name the same file or directory (resolved as above).
bool same_path(const std::string& a, const std::string& b);

}  // namespace trajcat
