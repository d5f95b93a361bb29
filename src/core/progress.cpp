#include "trajcat/core/progress.h"

#include <unistd.h>

#include <cmath>
#include <cstdio>

#include <fmt/format.h>

#include "trajcat/core/atomic_file.h"
#include "trajcat/core/error.h"

namespace trajcat {

std::string format_duration(double seconds) {
  if (!std::isfinite(seconds) || seconds < 0) return "?";
  auto s = static_cast<int64_t>(std::llround(seconds));
  if (s >= 3600) return fmt::format("{}h{:02}m", s / 3600, (s % 3600) / 60);
  if (s >= 60) return fmt::format("{}m{:02}s", s / 60, s % 60);
  return fmt::format("{}s", s);
}

ProgressLine::ProgressLine(std::string label, int64_t total, double every_s)
    : label_(std::move(label)),
      total_(total),
      every_s_(every_s),
      tty_(::isatty(STDERR_FILENO) != 0),
      start_(std::chrono::steady_clock::now()),
      last_print_(start_) {}

double ProgressLine::elapsed_s() const {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
}

void ProgressLine::update(int64_t step, const std::vector<std::pair<std::string, double>>& values) {
  auto now = std::chrono::steady_clock::now();
  if (first_step_ < 0) {
    first_step_ = step - 1;
    start_ = now;
  }
  bool last = step >= total_;
  if (!last && printed_ && std::chrono::duration<double>(now - last_print_).count() < every_s_) {
    return;
  }
  last_print_ = now;
  printed_ = true;
  double elapsed = std::chrono::duration<double>(now - start_).count();
  double rate = elapsed > 0 ? static_cast<double>(step - first_step_) / elapsed : 0.0;
  double eta = rate > 0 ? static_cast<double>(total_ - step) / rate : NAN;
  std::string line = fmt::format("{} {}/{}", label_, step, total_);
  for (const auto& [name, value] : values) line += fmt::format(" {} {:.5g}", name, value);
  line += fmt::format(" | {:.2f} it/s, elapsed {}, ETA {}", rate, format_duration(elapsed),
                      last ? "0s" : format_duration(eta));
  if (tty_) {
    std::fprintf(stderr, "\r\033[K%s", line.c_str());
    if (last) std::fputc('\n', stderr);
  } else {
    std::fprintf(stderr, "%s\n", line.c_str());
  }
  std::fflush(stderr);
}

void ProgressLine::finish() {
  if (tty_ && printed_) std::fputc('\n', stderr);
  printed_ = false;
}

namespace {

/// Rewrites a JSONL file keeping the records with "step" ≤ `step` (and records without a step).
void truncate_to_step(const std::string& path, int64_t step) {
  std::ifstream in(path);
  if (!in) return;  // nothing written yet
  std::string kept, line;
  while (std::getline(in, line)) {
    nlohmann::json record = nlohmann::json::parse(line, nullptr, /*allow_exceptions=*/false);
    if (record.is_discarded() || !record.is_object()) continue;
    const nlohmann::json& s = record.value("step", nlohmann::json());
    if (s.is_number_integer() && s.get<int64_t>() > step) continue;
    kept += line;
    kept += '\n';
  }
  in.close();
  write_file_atomic(path, kept);
}

}  // namespace

JsonlWriter::JsonlWriter(const std::string& path, bool append, int64_t resume_step) : path_(path) {
  if (append && resume_step >= 0) truncate_to_step(path, resume_step);
  out_.open(path, append ? std::ios::app : std::ios::trunc);
  TRAJCAT_CHECK(out_.good(), "cannot open metrics file '{}' for writing", path);
}

void JsonlWriter::write(const nlohmann::json& record) {
  out_ << record.dump() << '\n';
  out_.flush();
  TRAJCAT_CHECK(out_.good(), "writing metrics to '{}' failed", path_);
}

}  // namespace trajcat
