#include "trajcat/eval/sweep_merge.h"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <map>

#include <fmt/format.h>
#include <fmt/ranges.h>

#include "trajcat/core/atomic_file.h"
#include "trajcat/core/error.h"
#include "trajcat/core/message_text.h"
#include "trajcat/eval/closed_loop.h"

namespace trajcat::eval {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

json read_json_file(const std::string& path, const char* what) {
  TRAJCAT_CHECK(fs::is_regular_file(path), "sweep-merge: no {} '{}'", what, path);
  try {
    return json::parse(read_file(path));
  } catch (const std::exception& e) {
    fail("sweep-merge: {} '{}' cannot be read ({})", what, path, describe_json_error(e));
  }
}

/// A source's cell from its sweep.json entry, with its results from eval/<stem>.json.
SweepCell read_cell(const std::string& dir, const json& entry) {
  SweepCell cell;
  cell.task = entry.at("task").get<std::string>();
  cell.fs = entry.at("fs").get<double>();
  cell.method = entry.at("method").get<std::string>();
  cell.train_seed = entry.at("train_seed").get<uint64_t>();
  cell.train_wall_s = entry.value("train_wall_s", 0.0);
  const std::string path = (fs::path(dir) / "eval" / (sweep_cell_stem(cell) + ".json")).string();
  ClosedLoopReport report;
  try {
    report = ClosedLoopReport::from_json(read_json_file(path, "evaluation report"));
  } catch (const nlohmann::json::exception& e) {
    fail("sweep-merge: evaluation report '{}' is not a closed-loop report ({})", path,
         describe_json_error(e));
  }
  TRAJCAT_CHECK(report.task == cell.task && std::abs(report.fs - cell.fs) < 1e-9,
                "sweep-merge: '{}' evaluates {} at {:g} Hz, listed as {} at {:g} Hz", path,
                report.task, report.fs, cell.task, cell.fs);
  const int64_t listed = entry.value("episodes", report.episodes);
  TRAJCAT_CHECK(
      report.episodes == listed && static_cast<int64_t>(report.outcomes.size()) == report.episodes,
      "sweep-merge: '{}' holds {} episodes ({} outcomes), sweep.json lists {}", path,
      report.episodes, report.outcomes.size(), listed);
  record_cell_report(cell, report);
  return cell;
}

/// The tokenizer column of the sources table.
std::string tokenizer_text(const json& o) {
  const std::string file = o.value("cat_tokenizer", "");  // since --cat-tokenizer
  if (!file.empty()) return "the file " + file;
  return fmt::format("{}, {} steps × {}{}", o.at("cat_preset").get<std::string>(),
                     o.at("cat_steps").dump(), o.at("cat_batch").dump(),
                     // Written by sweeps since --cat-delta-units; older ones were per step.
                     o.value("cat_delta_units", "step") == "second" ? ", deltas per second" : "");
}

/// One row of the sources table: what the piece's cells were made with.
std::string source_row(const std::string& dir, const json& o) {
  return fmt::format("| {} | {} | {} | {} | {} | {}, {} steps × {} | {} | {} × {} |\n", dir,
                     fmt::join(o.at("tasks").get<std::vector<std::string>>(), ", "),
                     fmt::join(o.at("rates").get<std::vector<double>>(), ", "),
                     fmt::join(o.at("methods").get<std::vector<std::string>>(), ", "),
                     o.at("demos").dump(), o.at("policy_preset").get<std::string>(),
                     o.at("policy_steps").dump(), o.at("policy_batch").dump(), tokenizer_text(o),
                     o.at("episodes").dump(), o.at("train_seeds").dump());
}

struct MergedSources {
  FreqSweepOptions options;
  std::vector<SweepCell> cells;
  json sources = json::array();
  std::string budget_markdown;
};

void add_unique(std::vector<std::string>& to, const std::string& name) {
  if (std::find(to.begin(), to.end(), name) == to.end()) to.push_back(name);
}

/// Adds one source directory: its options, its tasks (each only once over every source) and
/// every cell with its evaluation.
void add_source(const std::string& dir, MergedSources& m,
                std::map<std::string, std::string>& task_source) {
  const std::string path = (fs::path(dir) / "sweep.json").string();
  const json sweep = read_json_file(path, "sweep report");
  try {
    const json& o = sweep.at("options");
    for (const auto& task : o.at("tasks").get<std::vector<std::string>>()) {
      const auto [it, fresh] = task_source.emplace(task, dir);
      TRAJCAT_CHECK(fresh, "sweep-merge: task '{}' is in both '{}' and '{}'; merge one of them",
                    task, it->second, dir);
      m.options.tasks.push_back(task);
    }
    for (double fs : o.at("rates").get<std::vector<double>>()) m.options.rates.push_back(fs);
    for (const auto& method : o.at("methods").get<std::vector<std::string>>()) {
      add_unique(m.options.methods, method);
    }
    for (const auto& entry : sweep.at("cells")) m.cells.push_back(read_cell(dir, entry));
    m.sources.push_back({{"dir", dir}, {"options", o}});
    m.budget_markdown += source_row(dir, o);
  } catch (const nlohmann::json::exception& e) {
    fail("sweep-merge: '{}' is not a freq-sweep report ({})", path, describe_json_error(e));
  }
}

}  // namespace

void SweepMergeOptions::validate() const {
  TRAJCAT_CHECK(!sweeps.empty(), "sweep-merge: no sweeps to merge (--sweeps)");
  TRAJCAT_CHECK(!out.empty(), "sweep-merge: no output directory (--out)");
  TRAJCAT_CHECK(bootstrap >= 100, "--bootstrap {}: expected at least 100 resamples", bootstrap);
}

FreqSweepResult merge_sweeps(const SweepMergeOptions& o) {
  o.validate();
  MergedSources m;
  m.options.tasks.clear();  // FreqSweepOptions' defaults; the sources set them
  m.options.rates.clear();
  m.options.methods.clear();
  std::map<std::string, std::string> task_source;
  for (const auto& dir : o.sweeps) add_source(dir, m, task_source);
  std::vector<double>& rates = m.options.rates;
  std::sort(rates.begin(), rates.end());
  rates.erase(std::unique(rates.begin(), rates.end()), rates.end());
  m.options.out = o.out;
  m.options.bootstrap = o.bootstrap;
  m.options.seed = o.seed;

  fs::create_directories(o.out);
  SweepLog log((fs::path(o.out) / "commands.log").string(), o.quiet);
  log.run(
      fmt::format("trajcat experiment sweep-merge --sweeps {} --bootstrap {} --seed {} --out {}",
                  fmt::join(o.sweeps, " "), o.bootstrap, o.seed, o.out));
  SweepReportNotes notes;
  notes.budget_markdown = fmt::format(
      "Merged from {} freq-sweep run(s); each task's demonstrations, tokenizer and "
      "policies come from its own run:\n\n| sweep | tasks | rates (Hz) | methods | "
      "demonstrations | policies | tokenizer | episodes × seeds |\n"
      "|---|---|---|---|---|---|---|---|\n{}",
      o.sweeps.size(), m.budget_markdown);
  notes.budget_markdown.pop_back();  // the last row's newline; the report adds its own
  notes.sources = m.sources;
  return write_sweep_report(m.options, m.cells, notes);
}

}  // namespace trajcat::eval
