#include "flag_checks.h"

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <set>
#include <thread>
#include <vector>

#include <fmt/format.h>

#include "trajcat/core/error.h"
#include "trajcat/core/message_text.h"
#include "trajcat/data/episode_selection.h"

namespace trajcat::cli {
namespace {

std::string shown(const std::string& text) { return "'" + printable(text, 40) + "'"; }

/// Parses a whole string as a double; nullopt-like false on trailing text or empty input.
bool parse_double(const std::string& text, double& value) {
  if (text.empty()) return false;
  char* end = nullptr;
  errno = 0;
  value = std::strtod(text.c_str(), &end);
  return end != nullptr && *end == '\0' && end != text.c_str();
}

bool parse_int(const std::string& text, int64_t& value) {
  if (text.empty()) return false;
  char* end = nullptr;
  errno = 0;
  long long v = std::strtoll(text.c_str(), &end, 10);
  if (end == nullptr || *end != '\0' || end == text.c_str() || errno == ERANGE) return false;
  value = v;
  return true;
}

std::string rate_problem(const std::string& item) {
  double v = 0;
  if (!parse_double(item, v)) return shown(item) + " is not a number of Hz";
  if (!std::isfinite(v) || v < kMinRateHz || v > kMaxRateHz) {
    return fmt::format("{} Hz is outside the supported rates, {:g} Hz to {:g} Hz",
                       printable(item, 40), kMinRateHz, kMaxRateHz);
  }
  return "";
}

std::vector<std::string> split(const std::string& text) {
  std::vector<std::string> out;
  size_t start = 0;
  while (true) {
    size_t comma = text.find(',', start);
    out.push_back(
        text.substr(start, comma == std::string::npos ? std::string::npos : comma - start));
    if (comma == std::string::npos) break;
    start = comma + 1;
  }
  return out;
}

}  // namespace

CLI::Validator rate_hz() { return CLI::Validator(rate_problem, "HZ"); }

CLI::Validator rate_list() {
  return CLI::Validator(
      [](const std::string& text) -> std::string {
        std::set<double> seen;
        for (const std::string& item : split(text)) {
          if (item.empty()) return "empty rate in the list " + shown(text) + " (e.g. 10,25,50)";
          std::string problem = rate_problem(item);
          if (!problem.empty()) return problem;
          double v = std::strtod(item.c_str(), nullptr);
          if (!seen.insert(v).second) return fmt::format("rate {:g} Hz is listed twice", v);
        }
        return "";
      },
      "HZ[,HZ...]");
}

CLI::Validator seconds(double min_s, double max_s) {
  return CLI::Validator(
      [min_s, max_s](const std::string& text) -> std::string {
        double v = 0;
        if (!parse_double(text, v)) return shown(text) + " is not a number of seconds";
        if (!std::isfinite(v) || v < min_s || v > max_s) {
          return fmt::format("{} s is outside {:g} s to {:g} s", printable(text, 40), min_s, max_s);
        }
        return "";
      },
      "SECONDS");
}

CLI::Validator count(int64_t min, int64_t max) {
  return CLI::Validator(
      [min, max](const std::string& text) -> std::string {
        int64_t v = 0;
        if (!parse_int(text, v)) return shown(text) + " is not an integer";
        if (v < min || v > max) return fmt::format("{} is outside {} to {}", v, min, max);
        return "";
      },
      "INT");
}

CLI::Validator threads() {
  return CLI::Validator(
      [](const std::string& text) -> std::string {
        int64_t v = 0;
        if (!parse_int(text, v)) return shown(text) + " is not an integer";
        if (v < 0 || v > kMaxThreads) {
          return fmt::format("{} threads: expected 0 (all cores) or 1 to {}", v, kMaxThreads);
        }
        return "";
      },
      "N");
}

CLI::Validator real(double min, double max) {
  return CLI::Validator(
      [min, max](const std::string& text) -> std::string {
        double v = 0;
        if (!parse_double(text, v)) return shown(text) + " is not a number";
        if (!std::isfinite(v) || v < min || v > max) {
          return fmt::format("{} is outside {:g} to {:g}", printable(text, 40), min, max);
        }
        return "";
      },
      "X");
}

CLI::Validator episode_list() {
  return CLI::Validator(
      [](const std::string& text) -> std::string {
        if (text.find_first_not_of(" \t") == std::string::npos) {
          return "empty episode list: give e.g. 0-89 or 0,3,7-9 (leave the flag out for all)";
        }
        try {
          data::EpisodeSelection::parse(text);
        } catch (const Error& e) {
          return e.what();
        }
        return "";
      },
      "LIST");
}

CLI::Validator name_list() {
  return CLI::Validator(
      [](const std::string& text) -> std::string {
        std::set<std::string> seen;
        for (const std::string& item : split(text)) {
          if (item.empty()) return "empty name in the list " + shown(text);
          if (!seen.insert(item).second) return shown(item) + " is listed twice";
        }
        return "";
      },
      "NAME[,NAME...]");
}

int resolve_threads(int threads) {
  TRAJCAT_CHECK(threads >= 0 && threads <= kMaxThreads,
                "--threads {}: expected 0 (all cores) or 1 to {}", threads, kMaxThreads);
  return threads > 0 ? threads
                     : static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
}

}  // namespace trajcat::cli

namespace trajcat::cli {

void add_overwrite_flag(CLI::App& command, bool& overwrite) {
  command.add_flag("--overwrite", overwrite,
                   "replace an existing output file of another kind (a dataset, a checkpoint, "
                   "JSON); an input is never overwritten");
}

}  // namespace trajcat::cli
