#include "trajcat/eval/closed_loop.h"

#include "trajcat/core/message_text.h"
#include "trajcat/policy/camera_input.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <limits>
#include <memory>
#include <string>
#include <utility>
#include <vector>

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
  if (task == "lift" || task == "drawer" || task == "place") return "cube_pos";
  if (task == "stack") return "cube_a_pos";
  if (task == "stack3") return "cube_b_pos";
  if (task == "peg-insert") return "peg_pos";
  return "";
}

/// Height of the grasped object over an episode: where it started, its highest, its last.
struct ObjectTrack {
  std::string name;  ///< observation key ("" = the task grasps nothing)
  double z0 = 0, z_max = -1e9, z_end = 0;
  void start(const sim::Observation& obs) {
    if (!name.empty()) z0 = z_max = z_end = obs.at(name)[2];
  }
  void update(const sim::Observation& obs) {
    if (name.empty()) return;
    z_end = obs.at(name)[2];
    z_max = std::max(z_max, z_end);
  }
  /// Why an episode that neither succeeded nor raised an error failed.
  std::string failure() const {
    if (!name.empty() && z_max - z0 >= 0.02 && z_end - z0 < 0.01) return "dropped_object";
    if (!name.empty() && z_max - z0 < 0.02) return "never_grasped";
    return "timeout";
  }
};

/// Renders the first render_episodes episodes to MP4 files (nothing without render_dir).
class EpisodeVideo {
 public:
  EpisodeVideo(const ClosedLoopOptions& o, sim::Env& env) : o_(o), env_(env) {
    if (o.render_dir.empty() || o.render_episodes <= 0) return;
    std::filesystem::create_directories(o.render_dir);
    renderer_ = std::make_unique<sim::OffscreenRenderer>(env.model(), 640, 480);
    camera_ = o.camera.empty() ? env.task().info().camera : o.camera;
  }
  /// Starts episode i's video (when it is rendered) with the first frame.
  void start(int i, uint64_t seed) {
    if (!renderer_ || i >= o_.render_episodes) return;
    path_ = (std::filesystem::path(o_.render_dir) /
             fmt::format("{}-{:g}hz-seed{}.mp4", o_.task, o_.fs, seed))
                .string();
    writer_ = std::make_unique<sim::VideoWriter>(path_, 640, 480, o_.fs);
    frame();
  }
  void frame() {
    if (writer_) writer_->write(renderer_->render(env_.data(), camera_));
  }
  /// Closes the episode's video; its path, or "" when none was made.
  std::string finish() {
    if (!writer_) return "";
    writer_->close();
    writer_.reset();
    return path_;
  }

 private:
  const ClosedLoopOptions& o_;
  sim::Env& env_;
  std::unique_ptr<sim::OffscreenRenderer> renderer_;
  std::unique_ptr<sim::VideoWriter> writer_;
  std::string camera_, path_;
};

/// Adds the configured cameras' frames to `obs` as "<camera>_image" when the actor reads it.
void add_camera_frames(sim::Env& env, const EpisodeActor& actor, sim::Observation& obs) {
  if (env.config().cameras.empty() || !actor.needs_observation()) return;
  for (const auto& [camera, image] : env.camera_images()) {
    obs[camera + "_image"] = policy::frame_values(image.rgb);
  }
}

/// Steps one episode to its end; an Error of the simulator ends it as "sim_error".
void run_episode(sim::Env& env, EpisodeActor& actor, ObjectTrack& track, EpisodeVideo& video,
                 sim::Observation obs, EpisodeOutcome& out) {
  try {
    for (int64_t step = 0;; ++step) {
      add_camera_frames(env, actor, obs);
      const std::vector<float> a = actor.act(obs, step);
      sim::Action action{};
      for (size_t k = 0; k < action.size() && k < a.size(); ++k) action[k] = a[k];
      sim::StepResult r = env.step(action);
      obs = std::move(r.obs);
      out.steps = r.info.step;
      out.time_s = r.info.time_s;
      out.clipped = r.info.clipped_total;
      track.update(obs);
      video.frame();
      if (r.done) {
        out.success = r.info.success;
        return;
      }
    }
  } catch (const Error& e) {
    out.success = false;
    out.failure = "sim_error";
    out.error = e.what();
  }
}

/// Success rate, Wilson interval and mean time to success from the outcomes.
void summarize(ClosedLoopReport& report, int episodes) {
  double time_sum = 0;
  for (const EpisodeOutcome& out : report.outcomes) {
    if (out.success) time_sum += out.time_s;
  }
  report.episodes = episodes;
  report.success_rate = static_cast<double>(report.successes) / episodes;
  report.interval = wilson_interval(report.successes, report.episodes);
  report.mean_time_to_success_s = report.successes > 0
                                      ? time_sum / static_cast<double>(report.successes)
                                      : std::numeric_limits<double>::quiet_NaN();
}

/// The policy in this process, receding horizon, reseeded per episode.
class InProcessActor : public EpisodeActor {
 public:
  InProcessActor(policy::Policy& policy, const ClosedLoopOptions& o)
      : policy_(policy),
        runner_(policy, o.fs, o.execute, policy.config().tasks.size() == 1 ? "" : o.task) {}
  void start(uint64_t seed, const sim::Observation&) override {
    policy_.reseed(seed);
    runner_.reset();
  }
  std::vector<float> act(const sim::Observation& obs, int64_t) override {
    return runner_.next(obs);
  }
  int64_t predictions() const override { return runner_.predictions(); }
  int64_t undecodable() const override { return runner_.undecodable(); }
  bool needs_observation() const override { return runner_.will_predict(); }

 private:
  policy::Policy& policy_;
  policy::RecedingHorizon runner_;
};

}  // namespace

void ClosedLoopOptions::validate() const {
  TRAJCAT_CHECK(std::isfinite(fs) && fs > 0, "--fs {}: impossible control rate", fs);
  TRAJCAT_CHECK(episodes >= 1, "--episodes {}: expected at least 1", episodes);
  TRAJCAT_CHECK(execute >= 0, "--execute {}: expected ≥ 0", execute);
  TRAJCAT_CHECK(time_limit_s >= 0, "--time-limit {}: expected ≥ 0", time_limit_s);
  TRAJCAT_CHECK(render_episodes >= 0, "--render-episodes {}: expected ≥ 0", render_episodes);
}

ClosedLoopOptions with_policy_cameras(const policy::PolicyConfig& config, ClosedLoopOptions o) {
  o.cameras.clear();
  for (const policy::CameraStream& camera : config.cameras) {
    const std::string suffix = "_image";
    const std::string& name = camera.name;
    TRAJCAT_CHECK(name.size() > suffix.size() &&
                      name.compare(name.size() - suffix.size(), suffix.size(), suffix) == 0 &&
                      camera.height == camera.width && camera.channels == 3,
                  "the policy sees camera stream '{}' ({}×{}×{}); the suite renders square RGB "
                  "streams named <camera>_image",
                  name, camera.height, camera.width, camera.channels);
    o.cameras.push_back(name.substr(0, name.size() - suffix.size()));
    o.image_size = static_cast<int>(camera.height);
  }
  return o;
}

ClosedLoopReport evaluate_policy(policy::Policy& policy, const ClosedLoopOptions& options) {
  const ClosedLoopOptions o = with_policy_cameras(policy.config(), options);
  o.validate();
  InProcessActor actor(policy, o);
  return evaluate_actor(actor, o);
}

ClosedLoopReport evaluate_actor(EpisodeActor& actor, const ClosedLoopOptions& o) {
  o.validate();
  const auto wall_start = std::chrono::steady_clock::now();
  sim::EnvConfig config;
  config.fs = o.fs;
  config.controller = o.controller;
  config.time_limit_s = o.time_limit_s;
  config.cameras = o.cameras;
  config.image_size = o.image_size;
  sim::Env env(o.task, config);
  EpisodeVideo video(o, env);

  ClosedLoopReport report;
  report.task = o.task;
  report.fs = o.fs;
  ProgressLine progress(fmt::format("eval {} @ {:g} Hz", o.task, o.fs), o.episodes, 5.0);
  for (int i = 0; i < o.episodes; ++i) {
    EpisodeOutcome out;
    out.seed = o.seed + static_cast<uint64_t>(i);
    const int64_t predictions_before = actor.predictions();
    const int64_t undecodable_before = actor.undecodable();
    sim::Observation obs = env.reset(out.seed);
    actor.start(out.seed, obs);
    ObjectTrack track{grasped_object(o.task)};
    track.start(obs);
    video.start(i, out.seed);
    run_episode(env, actor, track, video, std::move(obs), out);
    const std::string video_path = video.finish();
    if (!video_path.empty()) report.videos.push_back(video_path);
    out.predictions = actor.predictions() - predictions_before;
    out.undecodable = actor.undecodable() - undecodable_before;
    if (out.success) {
      ++report.successes;
    } else {
      if (out.failure.empty()) out.failure = track.failure();
      ++report.failures[out.failure];
    }
    report.outcomes.push_back(out);
    if (!o.quiet) {
      progress.update(i + 1, {{"success", static_cast<double>(report.successes) / (i + 1)}});
    }
  }
  if (!o.quiet) progress.finish();
  summarize(report, o.episodes);
  report.wall_s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - wall_start).count();
  return report;
}

json ClosedLoopReport::to_json() const {
  json episodes_json = json::array();
  int64_t undecodable = 0;
  for (const auto& e : outcomes) undecodable += e.undecodable;
  for (const auto& e : outcomes) {
    episodes_json.push_back({{"seed", e.seed},
                             {"success", e.success},
                             {"failure", e.failure},
                             {"steps", e.steps},
                             {"time_s", e.time_s},
                             {"predictions", e.predictions},
                             {"clipped", e.clipped},
                             {"undecodable", e.undecodable},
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
          {"undecodable_predictions", undecodable},
          {"videos", videos},
          {"wall_s", wall_s},
          {"runtime", runtime},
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
    r.runtime = j.value("runtime", json());
    for (const auto& e : j.at("outcomes")) {
      EpisodeOutcome o;
      o.seed = e.at("seed").get<uint64_t>();
      o.success = e.at("success").get<bool>();
      o.failure = e.at("failure").get<std::string>();
      o.steps = e.at("steps").get<int64_t>();
      o.time_s = e.at("time_s").get<double>();
      o.predictions = e.value("predictions", int64_t{0});
      o.clipped = e.value("clipped", int64_t{0});
      o.undecodable = e.value("undecodable", int64_t{0});
      o.error = e.value("error", "");
      r.outcomes.push_back(o);
    }
  } catch (const json::exception& e) {
    fail("evaluation report: {}", describe_json_error(e));
  }
  return r;
}

}  // namespace trajcat::eval
