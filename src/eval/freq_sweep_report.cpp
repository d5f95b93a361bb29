// Stage 5 of the frequency experiment: the table, CSV, JSON and plot (eval/freq_sweep.h).
#include <algorithm>
#include <cmath>
#include <filesystem>
#include <limits>
#include <map>
#include <tuple>

#include <fmt/format.h>

#include "trajcat/core/atomic_file.h"
#include "trajcat/eval/freq_sweep.h"
#include "trajcat/eval/line_plot.h"

namespace trajcat::eval {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

constexpr double kMissing = std::numeric_limits<double>::quiet_NaN();

/// Success (%) of each evaluated cell by (task, rate, method); NaN for a missing cell.
class SuccessTable {
 public:
  explicit SuccessTable(const std::vector<SweepCell>& cells) {
    for (const auto& c : cells) {
      if (c.evaluated) at_[{c.task, c.fs, c.method}] = 100.0 * c.success_rate;
    }
  }
  double operator()(const std::string& task, double fs, const std::string& method) const {
    auto it = at_.find({task, fs, method});
    return it == at_.end() ? kMissing : it->second;
  }

 private:
  std::map<std::tuple<std::string, double, std::string>, double> at_;
};

/// Mean of the finite values (NaN when none).
double finite_mean(const std::vector<double>& values) {
  double sum = 0;
  int n = 0;
  for (double x : values) {
    if (std::isfinite(x)) {
      sum += x;
      ++n;
    }
  }
  return n ? sum / n : kMissing;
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
    average.push_back(finite_mean(v));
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
      pair.push_back(finite_mean(v));
    }
    md += row_cells(pair);
  }
  std::vector<double> all;
  for (const auto& m : methods) {
    std::vector<double> v;
    for (const auto& t : tasks) {
      for (double fs : rates) v.push_back(success(t, fs, m));
    }
    all.push_back(finite_mean(v));
  }
  return md + row_cells(all) + "\n";
}

std::string cells_csv(const std::vector<SweepCell>& cells) {
  std::string csv =
      "task,fs,method,successes,episodes,success_rate,wilson_low,wilson_high,"
      "mean_time_to_success_s\n";
  for (const auto& c : cells) {
    csv += fmt::format("{},{:g},{},{},{},{:.4f},{:.4f},{:.4f},{}\n", c.task, c.fs, c.method,
                       c.successes, c.episodes, c.success_rate, c.ci_low, c.ci_high,
                       std::isfinite(c.mean_time_to_success_s)
                           ? fmt::format("{:.3f}", c.mean_time_to_success_s)
                           : std::string());
  }
  return csv;
}

json cells_json(const std::vector<SweepCell>& cells) {
  json out = json::array();
  for (const auto& c : cells) {
    out.push_back({{"task", c.task},
                   {"fs", c.fs},
                   {"method", c.method},
                   {"successes", c.successes},
                   {"episodes", c.episodes},
                   {"success_rate", c.success_rate},
                   {"wilson95", {c.ci_low, c.ci_high}},
                   {"train_wall_s", c.train_wall_s}});
  }
  return out;
}

/// Success against rate, one series per method, averaged over `tasks`.
Panel success_panel(const FreqSweepOptions& o, const std::vector<SweepCell>& cells,
                    const std::string& title, const std::vector<std::string>& tasks) {
  const SuccessTable success(cells);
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
      const double mean = finite_mean(v);
      if (std::isfinite(mean)) {
        s.x.push_back(fs);
        s.y.push_back(mean);
      }
    }
    p.series.push_back(s);
  }
  return p;
}

}  // namespace

std::string sweep_table_markdown(const std::vector<SweepCell>& cells,
                                 const std::vector<std::string>& tasks,
                                 const std::vector<double>& rates,
                                 const std::vector<std::string>& methods) {
  const SuccessTable success(cells);
  std::string md = header_rows(rates, methods);
  for (const auto& t : tasks) md += task_row(success, t, rates, methods);
  return md + average_row(success, tasks, rates, methods);
}

FreqSweepResult write_sweep_report(const FreqSweepOptions& o, const std::vector<SweepCell>& cells) {
  const fs::path out(o.out);
  FreqSweepResult result;
  result.cells = cells;
  result.table_path = (out / "table.md").string();
  result.csv_path = (out / "results.csv").string();
  result.plot_path = (out / "success.png").string();
  result.log_path = (out / "commands.log").string();
  const std::string budget = fmt::format(
      "Success rate (%) over {} closed-loop episodes per cell; {} demonstrations per task and "
      "rate; policies: preset {}, {} steps × batch {}; tokenizer: preset {}, {} steps × batch {} "
      "on every task and rate.\n\n",
      o.episodes, o.demos, o.policy_preset, o.policy_steps, o.policy_batch, o.cat_preset,
      o.cat_steps, o.cat_batch);
  write_file_atomic(result.table_path,
                    budget + sweep_table_markdown(cells, o.tasks, o.rates, o.methods));
  write_file_atomic(result.csv_path, cells_csv(cells));
  write_file_atomic((out / "sweep.json").string(),
                    json{{"options", o.to_json()}, {"cells", cells_json(cells)}}.dump(2) + "\n");
  std::vector<Panel> panels = {success_panel(o, cells, "average over tasks", o.tasks)};
  if (o.tasks.size() > 1) {
    for (const auto& t : o.tasks) panels.push_back(success_panel(o, cells, t, {t}));
  }
  write_line_plot_png(result.plot_path, panels, "freq-sweep: closed-loop success against rate");
  return result;
}

}  // namespace trajcat::eval
