// Stage 5 of the frequency experiment: the table, CSV, JSON and plot (eval/freq_sweep.h).
#include <algorithm>
#include <cmath>
#include <filesystem>
#include <limits>
#include <map>
#include <tuple>

#include <fmt/format.h>
#include <fmt/ranges.h>

#include "trajcat/core/atomic_file.h"
#include "trajcat/eval/freq_sweep.h"
#include "trajcat/eval/line_plot.h"

namespace trajcat::eval {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

constexpr double kMissing = std::numeric_limits<double>::quiet_NaN();

/// Success (%) of each (task, rate, method), the mean over its seeds; NaN for a missing one.
class SuccessTable {
 public:
  explicit SuccessTable(const std::vector<CellSummary>& cells) {
    for (const auto& c : cells) at_[{c.task, c.fs, c.method}] = &c;
  }
  double operator()(const std::string& task, double fs, const std::string& method) const {
    const CellSummary* c = find(task, fs, method);
    return c == nullptr ? kMissing : 100.0 * c->mean;
  }
  const CellSummary* find(const std::string& task, double fs, const std::string& method) const {
    auto it = at_.find({task, fs, method});
    return it == at_.end() ? nullptr : it->second;
  }

 private:
  std::map<std::tuple<std::string, double, std::string>, const CellSummary*> at_;
};

/// Mean of the values, NaN when any is missing (not finite) or there are none: an average over
/// tasks or rates is shown only where the method has every cell it averages, so a column with
/// a task or rate not run is not compared with complete ones.
double complete_mean(const std::vector<double>& values) {
  double sum = 0;
  for (double x : values) {
    if (!std::isfinite(x)) return kMissing;
    sum += x;
  }
  return values.empty() ? kMissing : sum / static_cast<double>(values.size());
}

/// " a | b |" with the best of several values bold and a missing one as "–".
std::string row_cells(const std::vector<double>& values) {
  double best = -1;
  for (double v : values) {
    if (std::isfinite(v)) best = std::max(best, v);
  }
  std::string s;
  for (double v : values) {
    if (!std::isfinite(v)) {
      s += " – |";
    } else if (values.size() > 1 && v == best) {
      s += fmt::format(" **{:.1f}** |", v);
    } else {
      s += fmt::format(" {:.1f} |", v);
    }
  }
  return s;
}

std::string header_rows(const std::vector<double>& rates, const std::vector<std::string>& methods) {
  std::string md = "| Task |";
  for (double fs : rates) {
    for (const auto& m : methods) md += fmt::format(" {:g} Hz {} |", fs, m);
  }
  for (const auto& m : methods) md += fmt::format(" Avg.(Task) {} |", m);
  md += "\n|---|";
  for (size_t i = 0; i < (rates.size() + 1) * methods.size(); ++i) md += "---|";
  return md + "\n";
}

/// One task: the methods side by side at every rate, then the task's average per method.
std::string task_row(const SuccessTable& success, const std::string& task,
                     const std::vector<double>& rates, const std::vector<std::string>& methods) {
  std::string md = "| " + task + " |";
  for (double fs : rates) {
    std::vector<double> pair;
    for (const auto& m : methods) pair.push_back(success(task, fs, m));
    md += row_cells(pair);
  }
  std::vector<double> average;
  for (const auto& m : methods) {
    std::vector<double> v;
    for (double fs : rates) v.push_back(success(task, fs, m));
    average.push_back(complete_mean(v));
  }
  return md + row_cells(average) + "\n";
}

/// The per-rate averages over tasks, then the overall average per method.
std::string average_row(const SuccessTable& success, const std::vector<std::string>& tasks,
                        const std::vector<double>& rates, const std::vector<std::string>& methods) {
  std::string md = "| Avg.(Frequency) |";
  for (double fs : rates) {
    std::vector<double> pair;
    for (const auto& m : methods) {
      std::vector<double> v;
      for (const auto& t : tasks) v.push_back(success(t, fs, m));
      pair.push_back(complete_mean(v));
    }
    md += row_cells(pair);
  }
  std::vector<double> all;
  for (const auto& m : methods) {
    std::vector<double> v;
    for (const auto& t : tasks) {
      for (double fs : rates) v.push_back(success(t, fs, m));
    }
    all.push_back(complete_mean(v));
  }
  return md + row_cells(all) + "\n";
}

std::string optional_number(double v) {
  return std::isfinite(v) ? fmt::format("{:.3f}", v) : std::string();
}

/// "type:n;type:n" (sorted by type), "" when there is none.
std::string failures_text(const std::map<std::string, int64_t>& failures, const char* sep) {
  std::string s;
  for (const auto& [type, n] : failures) {
    s += fmt::format("{}{} {}", s.empty() ? "" : sep, type, n);
  }
  return s;
}

std::string cells_csv(const std::vector<SweepCell>& cells) {
  std::string csv =
      "task,fs,method,train_seed,successes,episodes,success_rate,wilson_low,wilson_high,"
      "mean_time_to_success_s,failures\n";
  for (const auto& c : cells) {
    if (!c.evaluated) continue;
    csv += fmt::format("{},{:g},{},{},{},{},{:.4f},{:.4f},{:.4f},{},{}\n", c.task, c.fs, c.method,
                       c.train_seed, c.successes, c.episodes, c.success_rate, c.ci_low, c.ci_high,
                       optional_number(c.mean_time_to_success_s), failures_text(c.failures, ";"));
  }
  return csv;
}

std::string summary_csv(const SweepStatistics& stats) {
  std::string csv =
      "task,fs,method,seeds,episodes,successes,mean_success,bootstrap_low,bootstrap_high,"
      "per_seed,mean_time_to_success_s,failures\n";
  for (const auto& c : stats.cells) {
    std::vector<std::string> seeds;
    for (double v : c.per_seed) seeds.push_back(fmt::format("{:.4f}", v));
    csv += fmt::format("{},{:g},{},{},{},{},{:.4f},{:.4f},{:.4f},{},{},{}\n", c.task, c.fs,
                       c.method, c.seeds, c.episodes, c.successes, c.mean, c.ci.low, c.ci.high,
                       fmt::join(seeds, ";"), optional_number(c.mean_time_to_success_s),
                       failures_text(c.failures, ";"));
  }
  return csv;
}

json cells_json(const std::vector<SweepCell>& cells) {
  json out = json::array();
  for (const auto& c : cells) {
    if (!c.evaluated) continue;
    out.push_back(
        {{"task", c.task},
         {"fs", c.fs},
         {"method", c.method},
         {"train_seed", c.train_seed},
         {"successes", c.successes},
         {"episodes", c.episodes},
         {"success_rate", c.success_rate},
         {"wilson95", {c.ci_low, c.ci_high}},
         {"mean_time_to_success_s",
          std::isfinite(c.mean_time_to_success_s) ? json(c.mean_time_to_success_s) : json(nullptr)},
         {"failures", c.failures},
         {"train_wall_s", c.train_wall_s}});
  }
  return out;
}

json statistics_json(const SweepStatistics& stats) {
  json cells = json::array();
  for (const auto& c : stats.cells) {
    cells.push_back({{"task", c.task},
                     {"fs", c.fs},
                     {"method", c.method},
                     {"seeds", c.seeds},
                     {"episodes", c.episodes},
                     {"successes", c.successes},
                     {"per_seed", c.per_seed},
                     {"mean_success", c.mean},
                     {"bootstrap95", {c.ci.low, c.ci.high}},
                     {"failures", c.failures}});
  }
  json tests = json::array();
  for (const auto& t : stats.tests) {
    tests.push_back({{"hypothesis", t.hypothesis},
                     {"task", t.task},
                     {"estimate", t.estimate},
                     {"bootstrap95", {t.ci.low, t.ci.high}},
                     {"verdict", t.verdict}});
  }
  return {{"resamples", stats.resamples}, {"summary", cells}, {"hypotheses", tests}};
}

/// Success against rate, one series per method, averaged over `tasks` (a rate where the method
/// misses a task has no point; a method with no point has no series); with one task, every
/// point carries its bootstrap interval as an error bar.
Panel success_panel(const FreqSweepOptions& o, const SweepStatistics& stats,
                    const std::string& title, const std::vector<std::string>& tasks) {
  const SuccessTable success(stats.cells);
  Panel p;
  p.title = title;
  p.xlabel = "control rate (Hz)";
  p.ylabel = "success (%)";
  p.log_x = true;
  for (const auto& m : o.methods) {
    Series s;
    s.name = m;
    for (double fs : o.rates) {
      std::vector<double> v;
      for (const auto& t : tasks) v.push_back(success(t, fs, m));
      const double mean = complete_mean(v);
      if (!std::isfinite(mean)) continue;
      s.x.push_back(fs);
      s.y.push_back(mean);
      if (tasks.size() == 1) {
        const CellSummary* c = success.find(tasks[0], fs, m);
        s.low.push_back(100 * c->ci.low);
        s.high.push_back(100 * c->ci.high);
      }
    }
    if (!s.x.empty()) p.series.push_back(s);  // no legend entry for a method with no point
  }
  return p;
}

/// "62.3 (55.0–69.7)" in %, with the seeds' own values when there are several.
std::string interval_text(const CellSummary& c) {
  std::string s =
      fmt::format("{:.1f} ({:.1f}–{:.1f})", 100 * c.mean, 100 * c.ci.low, 100 * c.ci.high);
  if (c.per_seed.size() > 1) {
    std::vector<std::string> seeds;
    for (double v : c.per_seed) seeds.push_back(fmt::format("{:.0f}", 100 * v));
    s += fmt::format(" [{}]", fmt::join(seeds, ", "));
  }
  return s;
}

/// One row per (task, rate): every method's mean with its interval and seeds.
std::string intervals_markdown(const SweepStatistics& stats, const FreqSweepOptions& o) {
  const SuccessTable success(stats.cells);
  std::string md = fmt::format(
      "Mean success over training seeds (%) with a 95 % bootstrap interval over seeds and "
      "episodes ({} resamples), each seed's own success in brackets:\n\n| task | rate |",
      stats.resamples);
  for (const auto& m : o.methods) md += fmt::format(" {} |", m);
  md += "\n|---|---|";
  for (size_t i = 0; i < o.methods.size(); ++i) md += "---|";
  md += "\n";
  for (const auto& t : o.tasks) {
    for (double fs : o.rates) {
      md += fmt::format("| {} | {:g} Hz |", t, fs);
      for (const auto& m : o.methods) {
        const CellSummary* c = success.find(t, fs, m);
        md += c == nullptr ? std::string(" – |") : " " + interval_text(*c) + " |";
      }
      md += "\n";
    }
  }
  return md;
}

std::string hypotheses_markdown(const SweepStatistics& stats) {
  if (stats.tests.empty()) return "";
  std::string md =
      "H1: cat ≥ raw averaged over rates (mean over rates and seeds of cat − raw, points of "
      "success). H2: cat's success varies less across rates than raw's (standard deviation over "
      "rates of the seed-mean success, raw's − cat's, points). 95 % bootstrap intervals:\n\n"
      "| hypothesis | task | estimate | interval | verdict |\n|---|---|---|---|---|\n";
  for (const auto& t : stats.tests) {
    md += fmt::format("| {} | {} | {:+.1f} | {:+.1f} to {:+.1f} | {} |\n", t.hypothesis, t.task,
                      100 * t.estimate, 100 * t.ci.low, 100 * t.ci.high, t.verdict);
  }
  return md;
}

std::string outcomes_markdown(const SweepStatistics& stats) {
  std::string md =
      "Successes, mean simulated time to success and failures, over every seed:\n\n"
      "| task | rate | method | successes | time to success (s) | failures |\n"
      "|---|---|---|---|---|---|\n";
  for (const auto& c : stats.cells) {
    md += fmt::format("| {} | {:g} Hz | {} | {}/{} | {} | {} |\n", c.task, c.fs, c.method,
                      c.successes, c.episodes,
                      std::isfinite(c.mean_time_to_success_s)
                          ? fmt::format("{:.2f}", c.mean_time_to_success_s)
                          : std::string("–"),
                      c.failures.empty() ? std::string("–") : failures_text(c.failures, ", "));
  }
  return md;
}

/// "; tokenizer: ..." for the budget line, "" when no cat cell runs.
std::string tokenizer_note(const FreqSweepOptions& o) {
  if (std::find(o.methods.begin(), o.methods.end(), "cat") == o.methods.end()) return "";
  if (!o.cat_tokenizer.empty()) {
    return fmt::format("; tokenizer: the file {} (--cat-tokenizer)", o.cat_tokenizer);
  }
  return fmt::format("; tokenizer: preset {}, {} steps × batch {} on every task and rate",
                     o.cat_preset, o.cat_steps, o.cat_batch);
}

/// The budget line of one sweep's table.md.
std::string budget_markdown(const FreqSweepOptions& o) {
  return fmt::format(
      "Success rate (%) over {} closed-loop episodes per policy, the mean over {} training "
      "seed(s); {} demonstrations per task and rate; policies: preset {}, {} steps × batch {}{}.",
      o.episodes, o.train_seeds, o.demos, o.policy_preset, o.policy_steps, o.policy_batch,
      tokenizer_note(o));
}

/// table.md; `budget_note` (sweep-merge's table of sources) replaces the budget line.
std::string report_markdown(const FreqSweepOptions& o, const SweepStatistics& stats,
                            const std::string& budget_note) {
  std::string md = (budget_note.empty() ? budget_markdown(o) : budget_note) + "\n\n";
  md += sweep_table_markdown(stats.cells, o.tasks, o.rates, o.methods);
  md += "\n" + intervals_markdown(stats, o);
  const std::string h = hypotheses_markdown(stats);
  if (!h.empty()) md += "\n" + h;
  return md + "\n" + outcomes_markdown(stats);
}

}  // namespace

std::string sweep_table_markdown(const std::vector<CellSummary>& cells,
                                 const std::vector<std::string>& tasks,
                                 const std::vector<double>& rates,
                                 const std::vector<std::string>& methods) {
  const SuccessTable success(cells);
  std::string md = header_rows(rates, methods);
  for (const auto& t : tasks) md += task_row(success, t, rates, methods);
  return md + average_row(success, tasks, rates, methods);
}

FreqSweepResult write_sweep_report(const FreqSweepOptions& o, const std::vector<SweepCell>& cells,
                                   const SweepReportNotes& notes) {
  const fs::path out(o.out);
  FreqSweepResult result;
  result.cells = cells;
  result.statistics = summarize_sweep(cells, o.tasks, o.rates, o.methods, o.bootstrap, o.seed);
  result.table_path = (out / "table.md").string();
  result.csv_path = (out / "results.csv").string();
  result.summary_path = (out / "summary.csv").string();
  result.plot_path = (out / "success.png").string();
  result.log_path = (out / "commands.log").string();
  write_file_atomic(result.table_path,
                    report_markdown(o, result.statistics, notes.budget_markdown));
  write_file_atomic(result.csv_path, cells_csv(cells));
  write_file_atomic(result.summary_path, summary_csv(result.statistics));
  json j = {{"options", o.to_json()}, {"cells", cells_json(cells)}};
  if (!notes.sources.is_null()) j["sources"] = notes.sources;
  j.update(statistics_json(result.statistics));
  write_file_atomic((out / "sweep.json").string(), j.dump(2) + "\n");
  std::vector<Panel> panels = {success_panel(o, result.statistics, "average over tasks", o.tasks)};
  if (o.tasks.size() > 1) {
    for (const auto& t : o.tasks) panels.push_back(success_panel(o, result.statistics, t, {t}));
  }
  write_line_plot_png(result.plot_path, panels,
                      "freq-sweep: closed-loop success against rate (bars: bootstrap 95 %)");
  return result;
}

}  // namespace trajcat::eval
