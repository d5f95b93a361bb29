#pragma once
/// Atomic file output: write to a temporary file beside the target, fsync it, then rename it over
/// the target. A crash or an error mid-write leaves the previous target (or nothing) in place,
/// never a partial file.

#include <string>
#include <string_view>

namespace trajcat {

/// RAII guard for writers that need a real path (HDF5, third-party writers).
///   AtomicFile out(path);            // reserves "<dir>/.<name>.tmp-<pid>-<n>"
///   write_everything(out.temp_path());
///   out.commit();                    // fsync + rename onto `path`
/// If commit() is never reached (an exception), the destructor deletes the temporary file.
class AtomicFile {
 public:
  explicit AtomicFile(std::string target_path);
  ~AtomicFile();
  AtomicFile(const AtomicFile&) = delete;
  AtomicFile& operator=(const AtomicFile&) = delete;

  const std::string& temp_path() const { return temp_path_; }
  const std::string& target_path() const { return target_path_; }

  /// fsyncs the temporary file and renames it onto the target. Throws trajcat::Error on failure
  /// (and removes the temporary file).
  void commit();

 private:
  std::string target_path_;
  std::string temp_path_;
  bool committed_ = false;
};

/// Removes the temporary files ".<name>.tmp-<pid>-<n>" of `target_path` whose writing process
/// no longer exists (killed mid-write), warning about each; returns how many. Every
/// AtomicFile does this when it starts writing the same target, so nothing accumulates.
int remove_stale_temporaries(const std::string& target_path);

/// Writes `bytes` to `path` atomically. Throws trajcat::Error naming the path on failure.
void write_file_atomic(const std::string& path, std::string_view bytes);

/// Reads a whole file. Throws trajcat::Error naming the path when it is missing or unreadable.
std::string read_file(const std::string& path);

}  // namespace trajcat
