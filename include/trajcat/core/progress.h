#pragma once
/// Progress for long jobs: a line on stderr with step/total, named values, it/s and ETA
/// (rewritten in place on a terminal, one line per report otherwise), and JSONL metrics.

#include <chrono>
#include <cstdint>
#include <fstream>
#include <string>
#include <utility>
#include <vector>

#include <nlohmann/json.hpp>

namespace trajcat {

class ProgressLine {
 public:
  /// `every_s`: minimum seconds between printed lines (the last step always prints).
  ProgressLine(std::string label, int64_t total, double every_s = 2.0);
  /// Reports step `step` (1-based count of completed steps) with named values.
  void update(int64_t step, const std::vector<std::pair<std::string, double>>& values = {});
  /// Ends the in-place line.
  void finish();
  double elapsed_s() const;

 private:
  std::string label_;
  int64_t total_;
  double every_s_;
  bool tty_;
  int64_t first_step_ = -1;
  std::chrono::steady_clock::time_point start_, last_print_;
  bool printed_ = false;
};

/// Appends one JSON object per line to a file, flushing each line so a crash keeps what was
/// written. Throws trajcat::Error when the file cannot be opened.
class JsonlWriter {
 public:
  /// `append`: keep existing lines (resumed runs); otherwise truncate. With `append` and
  /// `resume_step` ≥ 0, lines of steps after `resume_step` (written by the interrupted run
  /// after its last checkpoint, about to be replayed) and unparsable lines (a line cut short
  /// by a kill) are dropped first, so the file holds exactly one line per step.
  JsonlWriter(const std::string& path, bool append, int64_t resume_step = -1);
  void write(const nlohmann::json& record);
  const std::string& path() const { return path_; }

 private:
  std::string path_;
  std::ofstream out_;
};

/// "1h02m", "3m05s", "12s".
std::string format_duration(double seconds);

}  // namespace trajcat
