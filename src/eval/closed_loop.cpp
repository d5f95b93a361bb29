#include "trajcat/eval/closed_loop.h"
#include "trajcat/core/message_text.h"

#include <chrono>
#include <cmath>
#include <filesystem>
#include <limits>
#include <memory>

#include <fmt/format.h>

#include "trajcat/core/error.h"
#include "trajcat/core/progress.h"
#include "trajcat/policy/policy.h"
#include "trajcat/sim/env.h"
#include "trajcat/sim/renderer.h"
#include "trajcat/sim/video_writer.h"

namespace trajcat::eval {
namespace {

using nlohmann::json;

/// The object a task's expert picks up, whose height tells a drop from a miss ("" = none).
std::string grasped_object(const std::string& task) {
  if (task == "lift" || task == "drawer") return "cube_pos";
  if (task == "stack") return "cube_a_pos";
  if (task == "stack3") return "cube_b_pos";
  if (task == "peg-insert") return "peg_pos";
  return "";
}

}  // namespace

void ClosedLoopOptions::validate() const {
  TRAJCAT_CHECK(std::isfinite(fs) && fs > 0, "--fs {}: impossible control rate", fs);
  TRAJCAT_CHECK(episodes >= 1, "--episodes {}: expected at least 1", episodes);
  TRAJCAT_CHECK(execute >= 0, "--execute {}: expected ≥ 0", execute);
  TRAJCAT_CHECK(time_limit_s >= 0, "--time-limit {}: expected ≥ 0", time_limit_s);
  TRAJCAT_CHECK(render_episodes >= 0, "--render-episodes {}: expected ≥ 0", render_episodes);
}

ClosedLoopReport evaluate_policy(policy::Policy& policy, const ClosedLoopOptions& o) {
  o.validate();
  const auto wall_start = std::chrono::steady_clock::now();
  sim::EnvConfig config;
  config.fs = o.fs;
  config.controller = o.controller;
  config.time_limit_s = o.time_limit_s;
  sim::Env env(o.task, config);
  const std::string object = grasped_object(o.task);
  const std::string task_name = policy.config().tasks.size() == 1 ? "" : o.task;
  policy::RecedingHorizon runner(policy, o.fs, o.execute, task_name);

  std::unique_ptr<sim::OffscreenRenderer> renderer;
  if (!o.render_dir.empty() && o.render_episodes > 0) {
    std::filesystem::create_directories(o.render_dir);
    renderer = std::make_unique<sim::OffscreenRenderer>(env.model(), 640, 480);
  }
  const std::string camera = o.camera.empty() ? env.task().info().camera : o.camera;

  ClosedLoopReport report;
  report.task = o.task;
  report.fs = o.fs;
  ProgressLine progress(fmt::format("eval {} @ {:g} Hz", o.task, o.fs), o.episodes, 5.0);
  double time_sum = 0;
  for (int i = 0; i < o.episodes; ++i) {
    EpisodeOutcome out;
    out.seed = o.seed + static_cast<uint64_t>(i);
    policy.reseed(out.seed);
    runner.reset();
    const int64_t predictions_before = runner.predictions();
    sim::Observation obs = env.reset(out.seed);
    double z0 = 0, z_max = -1e9, z_end = 0;
    if (!object.empty()) z0 = z_max = z_end = obs.at(object)[2];
    std::unique_ptr<sim::VideoWriter> video;
    std::string video_path;
    if (renderer && i < o.render_episodes) {
      video_path = (std::filesystem::path(o.render_dir) /
                    fmt::format("{}-{:g}hz-seed{}.mp4", o.task, o.fs, out.seed))
                       .string();
      video = std::make_unique<sim::VideoWriter>(video_path, 640, 480, o.fs);
      video->write(renderer->render(env.data(), camera));
    }
    try {
      while (true) {
        const std::vector<float> a = runner.next(obs);
        sim::Action action{};
        for (size_t k = 0; k < action.size() && k < a.size(); ++k) action[k] = a[k];
        sim::StepResult r = env.step(action);
        obs = std::move(r.obs);
        out.steps = r.info.step;
        out.time_s = r.info.time_s;
        out.clipped = r.info.clipped_total;
        if (!object.empty()) {
          z_end = obs.at(object)[2];
          z_max = std::max(z_max, z_end);
        }
        if (video) video->write(renderer->render(env.data(), camera));
        if (r.done) {
          out.success = r.info.success;
          break;
        }
      }
    } catch (const Error& e) {
      out.success = false;
      out.failure = "sim_error";
      out.error = e.what();
    }
    if (video) {
      video->close();
      report.videos.push_back(video_path);
    }
    out.predictions = runner.predictions() - predictions_before;
    if (out.success) {
      ++report.successes;
      time_sum += out.time_s;
    } else if (out.failure.empty()) {
      if (!object.empty() && z_max - z0 >= 0.02 && z_end - z0 < 0.01) {
        out.failure = "dropped_object";
      } else if (!object.empty() && z_max - z0 < 0.02) {
        out.failure = "never_grasped";
      } else {
        out.failure = "timeout";
      }
    }
    if (!out.success) ++report.failures[out.failure];
    report.outcomes.push_back(out);
    if (!o.quiet) {
      progress.update(i + 1, {{"success", static_cast<double>(report.successes) / (i + 1)}});
    }
  }
  if (!o.quiet) progress.finish();
  report.episodes = o.episodes;
  report.success_rate = static_cast<double>(report.successes) / o.episodes;
  report.interval = wilson_interval(report.successes, report.episodes);
  report.mean_time_to_success_s = report.successes > 0
                                      ? time_sum / static_cast<double>(report.successes)
                                      : std::numeric_limits<double>::quiet_NaN();
  report.wall_s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - wall_start).count();
  return report;
}

json ClosedLoopReport::to_json() const {
  json episodes_json = json::array();
  for (const auto& e : outcomes) {
    episodes_json.push_back({{"seed", e.seed},
                             {"success", e.success},
                             {"failure", e.failure},
                             {"steps", e.steps},
                             {"time_s", e.time_s},
                             {"predictions", e.predictions},
                             {"clipped", e.clipped},
                             {"error", e.error}});
  }
  return {{"task", task},
          {"fs", fs},
          {"episodes", episodes},
          {"successes", successes},
          {"success_rate", success_rate},
          {"wilson95", {interval.low, interval.high}},
          {"mean_time_to_success_s",
           std::isfinite(mean_time_to_success_s) ? json(mean_time_to_success_s) : json(nullptr)},
          {"failures", failures},
          {"videos", videos},
          {"wall_s", wall_s},
          {"outcomes", episodes_json}};
}

ClosedLoopReport ClosedLoopReport::from_json(const json& j) {
  ClosedLoopReport r;
  try {
    r.task = j.at("task").get<std::string>();
    r.fs = j.at("fs").get<double>();
    r.episodes = j.at("episodes").get<int64_t>();
    r.successes = j.at("successes").get<int64_t>();
    r.success_rate = j.at("success_rate").get<double>();
    r.interval = {j.at("wilson95").at(0).get<double>(), j.at("wilson95").at(1).get<double>()};
    const json& t = j.at("mean_time_to_success_s");
    r.mean_time_to_success_s =
        t.is_null() ? std::numeric_limits<double>::quiet_NaN() : t.get<double>();
    r.failures = j.at("failures").get<std::map<std::string, int64_t>>();
    r.wall_s = j.value("wall_s", 0.0);
    for (const auto& e : j.at("outcomes")) {
      EpisodeOutcome o;
      o.seed = e.at("seed").get<uint64_t>();
      o.success = e.at("success").get<bool>();
      o.failure = e.at("failure").get<std::string>();
      o.steps = e.at("steps").get<int64_t>();
      o.time_s = e.at("time_s").get<double>();
      o.predictions = e.value("predictions", int64_t{0});
      o.clipped = e.value("clipped", int64_t{0});
      o.error = e.value("error", "");
      r.outcomes.push_back(o);
    }
  } catch (const json::exception& e) {
    fail("evaluation report: {}", describe_json_error(e));
  }
  return r;
}

}  // namespace trajcat::eval
