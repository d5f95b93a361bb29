// The report of `experiment ablate` (eval/ablation.h): a table per study, CSV, JSON, plot.
#include <cmath>
#include <filesystem>
#include <map>

#include <fmt/format.h>
#include <fmt/ranges.h>

#include "trajcat/core/atomic_file.h"
#include "trajcat/eval/ablation.h"
#include "trajcat/eval/line_plot.h"

namespace trajcat::eval {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

/// The rows of one study: the reference first, then the study's variants.
std::vector<const AblationRow*> study_rows(const std::vector<AblationRow>& rows,
                                           const std::string& study) {
  std::vector<const AblationRow*> out;
  for (const auto& r : rows) {
    if (r.variant.reference || r.variant.study == study) out.push_back(&r);
  }
  return out;
}

std::string study_title(const std::string& study) {
  if (study == "pos") return "Positional encoding";
  if (study == "k") return "Number of latent tokens K";
  if (study == "lambda") return "Dispersive weight λ";
  return "Decoder mask";
}

/// `cells` table cells of a stage that --report-only found unfinished.
std::string not_finished(size_t cells) {
  std::string md;
  for (size_t i = 0; i < cells; ++i) md += " not finished |";
  return md;
}

std::string study_table(const AblationOptions& o, const std::vector<const AblationRow*>& rows) {
  std::string md = "| variant |";
  std::string rule = "|---|";
  for (double fs : o.recon_rates) {
    if (o.recon_data.empty()) break;
    md += fmt::format(" NMSE {:g} Hz |", fs);
    rule += "---|";
  }
  for (const auto& t : o.tasks) {
    for (double fs : o.rates) {
      md += fmt::format(" {} {:g} Hz (%) |", t, fs);
      rule += "---|";
    }
  }
  md += "\n" + rule + "\n";
  for (const AblationRow* r : rows) {
    md += fmt::format("| {}{} |", r->variant.label, r->variant.reference ? " (reference)" : "");
    for (const auto& [fs, nmse] : r->recon) md += fmt::format(" {:.3e} |", nmse);
    if (r->recon.empty() && !o.recon_data.empty()) md += not_finished(o.recon_rates.size());
    for (const auto& c : r->success) {
      md += fmt::format(" {:.1f} ({:.1f}–{:.1f}) |", 100 * c.mean, 100 * c.ci.low, 100 * c.ci.high);
    }
    if (r->success.empty()) md += not_finished(o.tasks.size() * o.rates.size());
    md += "\n";
  }
  return md;
}

std::string report_markdown(const AblationOptions& o, const std::vector<AblationRow>& rows) {
  std::string md = fmt::format(
      "Tokenizer ablations: every variant changes one setting of train-tokenizer's recipe "
      "(preset {}, {} steps × batch {}).{}{}\n",
      o.cat_preset, o.cat_steps, o.cat_batch,
      o.recon_data.empty()
          ? std::string()
          : fmt::format(" Reconstruction: trained on episodes {} of {}, NMSE against the "
                        "recorded actions on episodes {}.",
                        o.recon_train_episodes, fmt::join(o.recon_data, ", "),
                        o.recon_test_episodes),
      o.tasks.empty()
          ? std::string()
          : fmt::format(" Closed loop: cat policies (preset {}, {} steps × batch {}), {} "
                        "demonstrations per task and rate, {} training seed(s) × {} episodes; "
                        "mean success with its 95 % bootstrap interval.",
                        o.policy_preset, o.policy_steps, o.policy_batch, o.demos, o.train_seeds,
                        o.episodes));
  for (const auto& study : o.studies) {
    md += fmt::format("\n### {}\n\n", study_title(study)) + study_table(o, study_rows(rows, study));
  }
  return md;
}

std::string rows_csv(const std::vector<AblationRow>& rows) {
  std::string csv = "study,variant,label,measure,task,fs,value,low,high\n";
  for (const auto& r : rows) {
    for (const auto& [fs, nmse] : r.recon) {
      csv += fmt::format("{},{},\"{}\",nmse,,{:g},{:.6e},,\n", r.variant.study, r.variant.name,
                         r.variant.label, fs, nmse);
    }
    for (const auto& c : r.success) {
      csv +=
          fmt::format("{},{},\"{}\",success,{},{:g},{:.4f},{:.4f},{:.4f}\n", r.variant.study,
                      r.variant.name, r.variant.label, c.task, c.fs, c.mean, c.ci.low, c.ci.high);
    }
  }
  return csv;
}

json rows_json(const AblationOptions& o, const std::vector<AblationRow>& rows) {
  json out = json::array();
  for (const auto& r : rows) {
    json recon = json::array(), success = json::array();
    for (const auto& [fs, nmse] : r.recon) recon.push_back({{"fs", fs}, {"nmse", nmse}});
    for (const auto& c : r.success) {
      success.push_back({{"task", c.task},
                         {"fs", c.fs},
                         {"per_seed", c.per_seed},
                         {"mean_success", c.mean},
                         {"bootstrap95", {c.ci.low, c.ci.high}}});
    }
    out.push_back({{"study", r.variant.study},
                   {"variant", r.variant.name},
                   {"label", r.variant.label},
                   {"overrides", r.variant.overrides},
                   {"finished", r.finished},
                   {"reconstruction", recon},
                   {"success", success}});
  }
  return {{"options", o.to_json()}, {"rows", out}};
}

/// Per study: reconstruction NMSE and success against the variant's position in the table.
std::vector<Panel> study_panels(const AblationOptions& o, const std::vector<AblationRow>& rows) {
  std::vector<Panel> panels;
  for (const auto& study : o.studies) {
    const auto sr = study_rows(rows, study);
    std::vector<std::pair<double, std::string>> ticks;
    for (size_t i = 0; i < sr.size(); ++i) ticks.emplace_back(i + 1, sr[i]->variant.label);
    if (!o.recon_data.empty()) {
      Panel p{study_title(study), "variant", "held-out NMSE", false, true, {}, ticks};
      for (size_t k = 0; k < o.recon_rates.size(); ++k) {
        Series s{fmt::format("{:g} Hz", o.recon_rates[k]), {}, {}};
        for (size_t i = 0; i < sr.size(); ++i) {
          s.x.push_back(static_cast<double>(i + 1));
          s.y.push_back(k < sr[i]->recon.size() ? sr[i]->recon[k].second : NAN);
        }
        p.series.push_back(s);
      }
      panels.push_back(p);
    }
    if (!o.tasks.empty()) {
      Panel p{study_title(study), "variant", "success (%)", false, false, {}, ticks};
      std::map<std::string, Series> by_cell;
      for (size_t i = 0; i < sr.size(); ++i) {
        for (const auto& c : sr[i]->success) {
          Series& s = by_cell[fmt::format("{} {:g} Hz", c.task, c.fs)];
          s.name = fmt::format("{} {:g} Hz", c.task, c.fs);
          s.x.push_back(static_cast<double>(i + 1));
          s.y.push_back(100 * c.mean);
          s.low.push_back(100 * c.ci.low);
          s.high.push_back(100 * c.ci.high);
        }
      }
      for (auto& [name, s] : by_cell) p.series.push_back(s);
      panels.push_back(p);
    }
  }
  return panels;
}

}  // namespace

AblationResult write_ablation_report(const AblationOptions& o,
                                     const std::vector<AblationRow>& rows) {
  const fs::path out(o.out);
  AblationResult result;
  result.rows = rows;
  result.table_path = (out / "table.md").string();
  result.csv_path = (out / "results.csv").string();
  result.plot_path = (out / "ablation.png").string();
  write_file_atomic(result.table_path, report_markdown(o, rows));
  write_file_atomic(result.csv_path, rows_csv(rows));
  write_file_atomic((out / "ablation.json").string(), rows_json(o, rows).dump(2) + "\n");
  write_line_plot_png(result.plot_path, study_panels(o, rows), "experiment ablate", 1400, 900);
  return result;
}

}  // namespace trajcat::eval
