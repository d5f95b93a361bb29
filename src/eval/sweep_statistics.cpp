#include "trajcat/eval/sweep_statistics.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <random>
#include <tuple>

#include <fmt/format.h>

#include "trajcat/core/error.h"
#include "trajcat/eval/freq_sweep.h"

namespace trajcat::eval {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

using Key = std::tuple<std::string, double, std::string>;

/// The evaluated seeds of one (task, rate, method): episode successes per seed.
struct SeedOutcomes {
  std::vector<const SweepCell*> seeds;
};

std::map<Key, SeedOutcomes> group_cells(const std::vector<SweepCell>& cells) {
  std::map<Key, SeedOutcomes> groups;
  for (const auto& c : cells) {
    if (!c.evaluated) continue;
    TRAJCAT_CHECK(static_cast<int64_t>(c.episode_success.size()) == c.episodes,
                  "sweep statistics: {} {:g} Hz {} seed {} has {} episode outcomes for {} "
                  "episodes",
                  c.task, c.fs, c.method, c.train_seed, c.episode_success.size(), c.episodes);
    TRAJCAT_CHECK(c.episodes > 0, "sweep statistics: {} {:g} Hz {} seed {} has no episodes", c.task,
                  c.fs, c.method, c.train_seed);
    groups[{c.task, c.fs, c.method}].seeds.push_back(&c);
  }
  for (auto& [key, g] : groups) {
    std::sort(g.seeds.begin(), g.seeds.end(),
              [](const SweepCell* a, const SweepCell* b) { return a->train_seed < b->train_seed; });
  }
  return groups;
}

double mean_of(const std::vector<double>& v) {
  if (v.empty()) return kNaN;
  double s = 0;
  for (double x : v) s += x;
  return s / static_cast<double>(v.size());
}

/// Population standard deviation.
double spread_of(const std::vector<double>& v) {
  const double m = mean_of(v);
  double s = 0;
  for (double x : v) s += (x - m) * (x - m);
  return std::sqrt(s / static_cast<double>(v.size()));
}

CellSummary summarize_group(const Key& key, const SeedOutcomes& g) {
  CellSummary s;
  std::tie(s.task, s.fs, s.method) = key;
  s.seeds = static_cast<int>(g.seeds.size());
  double time_sum = 0;
  for (const SweepCell* c : g.seeds) {
    s.per_seed.push_back(static_cast<double>(c->successes) / static_cast<double>(c->episodes));
    s.episodes += c->episodes;
    s.successes += c->successes;
    if (c->successes > 0) time_sum += c->mean_time_to_success_s * static_cast<double>(c->successes);
    for (const auto& [type, n] : c->failures) s.failures[type] += n;
  }
  s.mean = mean_of(s.per_seed);
  s.mean_time_to_success_s = s.successes > 0 ? time_sum / static_cast<double>(s.successes) : kNaN;
  return s;
}

/// The cell means of one bootstrap resample (or of the data, with identity draws).
using Means = std::map<Key, double>;

/// One two-stage resample: per (task, rate), shared seed and episode draws for every method.
Means resample_means(const std::map<Key, SeedOutcomes>& groups, std::mt19937_64& rng) {
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  Means means;
  std::pair<std::string, double> current{"", -1.0};
  std::vector<double> seed_draws, episode_draws;
  size_t stride = 0;  // episode draws per seed draw
  for (const auto& [key, g] : groups) {
    const std::pair<std::string, double> task_rate{std::get<0>(key), std::get<1>(key)};
    if (task_rate != current) {  // groups are ordered by (task, rate, method)
      current = task_rate;
      size_t max_seeds = 0, max_episodes = 0;
      for (auto it = groups.lower_bound({task_rate.first, task_rate.second, ""});
           it != groups.end() && std::get<0>(it->first) == task_rate.first &&
           std::get<1>(it->first) == task_rate.second;
           ++it) {
        max_seeds = std::max(max_seeds, it->second.seeds.size());
        for (const SweepCell* c : it->second.seeds) {
          max_episodes = std::max(max_episodes, c->episode_success.size());
        }
      }
      seed_draws.resize(max_seeds);
      for (double& d : seed_draws) d = unit(rng);
      stride = max_episodes;
      episode_draws.resize(max_seeds * stride);
      for (double& d : episode_draws) d = unit(rng);
    }
    const size_t n_seeds = g.seeds.size();
    double sum = 0;
    for (size_t k = 0; k < n_seeds; ++k) {
      const SweepCell& c =
          *g.seeds[std::min(n_seeds - 1, static_cast<size_t>(seed_draws[k] * n_seeds))];
      const size_t n = c.episode_success.size();
      int64_t hits = 0;
      for (size_t e = 0; e < n; ++e) {
        const size_t draw = static_cast<size_t>(episode_draws[k * stride + e] * n);
        hits += c.episode_success[std::min(n - 1, draw)];
      }
      sum += static_cast<double>(hits) / static_cast<double>(n);
    }
    means[key] = sum / static_cast<double>(n_seeds);
  }
  return means;
}

/// H1 and H2 of one task from cell means; NaN where they cannot be formed.
std::pair<double, double> hypotheses_of(const Means& m, const std::string& task,
                                        const std::vector<double>& rates) {
  std::vector<double> diff, cat, raw;
  for (double fs : rates) {
    auto c = m.find({task, fs, "cat"});
    auto r = m.find({task, fs, "raw"});
    if (c == m.end() || r == m.end()) continue;
    diff.push_back(c->second - r->second);
    cat.push_back(c->second);
    raw.push_back(r->second);
  }
  if (diff.empty()) return {kNaN, kNaN};
  return {mean_of(diff), cat.size() >= 2 ? spread_of(raw) - spread_of(cat) : kNaN};
}

Interval percentile_interval(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  auto at = [&](double q) {
    const double pos = q * static_cast<double>(v.size() - 1);
    const size_t i = static_cast<size_t>(pos);
    const double f = pos - static_cast<double>(i);
    return i + 1 < v.size() ? v[i] * (1 - f) + v[i + 1] * f : v[i];
  };
  return {at(0.025), at(0.975)};
}

std::string verdict_of(const std::string& hypothesis, const Interval& ci) {
  const bool h1 = hypothesis == "H1";
  if (ci.low > 0) {
    return h1 ? "cat ahead (interval above 0)" : "cat varies less across rates (interval above 0)";
  }
  if (ci.high < 0) {
    return h1 ? "raw ahead (interval below 0)" : "raw varies less across rates (interval below 0)";
  }
  return "no difference resolved (interval includes 0)";
}

/// Per-task statistics plus their mean over tasks ("all").
std::vector<std::pair<std::string, std::pair<double, double>>> all_hypotheses(
    const Means& m, const std::vector<std::string>& tasks, const std::vector<double>& rates) {
  std::vector<std::pair<std::string, std::pair<double, double>>> out;
  std::vector<double> h1, h2;
  for (const auto& t : tasks) {
    auto h = hypotheses_of(m, t, rates);
    if (!std::isfinite(h.first)) continue;
    out.push_back({t, h});
    h1.push_back(h.first);
    if (std::isfinite(h.second)) h2.push_back(h.second);
  }
  if (out.size() > 1) {
    out.push_back({"all", {mean_of(h1), h2.size() == out.size() ? mean_of(h2) : kNaN}});
  }
  return out;
}

std::vector<HypothesisTest> test_hypotheses(const std::map<Key, SeedOutcomes>& groups,
                                            const Means& data,
                                            const std::vector<std::string>& tasks,
                                            const std::vector<double>& rates, int resamples,
                                            uint64_t seed) {
  const auto estimates = all_hypotheses(data, tasks, rates);
  std::vector<std::vector<double>> h1(estimates.size()), h2(estimates.size());
  std::mt19937_64 rng(seed);
  for (int b = 0; b < resamples; ++b) {
    const auto sample = all_hypotheses(resample_means(groups, rng), tasks, rates);
    for (size_t i = 0; i < estimates.size(); ++i) {
      h1[i].push_back(sample[i].second.first);
      h2[i].push_back(sample[i].second.second);
    }
  }
  std::vector<HypothesisTest> tests;
  for (const char* name : {"H1", "H2"}) {
    for (size_t i = 0; i < estimates.size(); ++i) {
      const bool is_h1 = std::string(name) == "H1";
      const double estimate = is_h1 ? estimates[i].second.first : estimates[i].second.second;
      if (!std::isfinite(estimate)) continue;
      HypothesisTest t;
      t.hypothesis = name;
      t.task = estimates[i].first;
      t.estimate = estimate;
      t.ci = percentile_interval(is_h1 ? h1[i] : h2[i]);
      t.verdict = verdict_of(name, t.ci);
      tests.push_back(t);
    }
  }
  return tests;
}

}  // namespace

SweepStatistics summarize_sweep(const std::vector<SweepCell>& cells,
                                const std::vector<std::string>& tasks,
                                const std::vector<double>& rates,
                                const std::vector<std::string>& methods, int resamples,
                                uint64_t seed) {
  TRAJCAT_CHECK(resamples >= 100, "sweep statistics: {} bootstrap resamples; expected ≥ 100",
                resamples);
  const std::map<Key, SeedOutcomes> groups = group_cells(cells);
  SweepStatistics stats;
  stats.resamples = resamples;
  Means data;
  std::map<Key, std::vector<double>> samples;
  std::mt19937_64 rng(seed);
  for (int b = 0; b < resamples; ++b) {
    for (const auto& [key, mean] : resample_means(groups, rng)) samples[key].push_back(mean);
  }
  for (const auto& task : tasks) {
    for (double fs : rates) {
      for (const auto& method : methods) {
        auto it = groups.find({task, fs, method});
        if (it == groups.end()) continue;
        CellSummary s = summarize_group(it->first, it->second);
        s.ci = percentile_interval(samples.at(it->first));
        data[it->first] = s.mean;
        stats.cells.push_back(std::move(s));
      }
    }
  }
  stats.tests = test_hypotheses(groups, data, tasks, rates, resamples, seed + 1);
  return stats;
}

}  // namespace trajcat::eval
