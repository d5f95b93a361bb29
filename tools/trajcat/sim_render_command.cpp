// trajcat sim render: offscreen frames of an expert rollout (or of a recorded episode) through
// OSMesa: a directory of PNG frames, an MP4 (ffmpeg), or one PNG of evenly spaced frames.

#include <filesystem>
#include <memory>

#include <fmt/format.h>

#include "flag_checks.h"
#include "sim_commands.h"
#include "trajcat/core/error.h"
#include "trajcat/core/output_guard.h"
#include "trajcat/core/progress.h"
#include "trajcat/data/dataset_io.h"
#include "trajcat/sim/renderer.h"
#include "trajcat/sim/rollout.h"
#include "trajcat/sim/video_writer.h"

namespace trajcat::cli {
namespace {

namespace fs = std::filesystem;

struct RenderArgs {
  std::string task;
  double fs = 20.0;
  uint64_t seed = 0;
  std::string out;
  std::string camera;
  int width = 640;
  int height = 480;
  int frames = 1;
  int columns = 0;
  int every = 1;
  std::string from;
  int64_t episode = 0;
  bool overwrite = false;
  SimFlags sim;
};

bool ends_with(const std::string& s, const std::string& suffix) {
  return s.size() >= suffix.size() &&
         s.compare(s.size() - suffix.size(), suffix.size(), suffix) == 0;
}

/// The states to render: an expert rollout, or a recorded episode replayed from its first state.
std::vector<std::vector<float>> rollout_states(const RenderArgs& a, std::unique_ptr<sim::Env>& env,
                                               std::string& label) {
  std::vector<std::vector<float>> states;
  if (!a.from.empty()) {
    data::LoadOptions options;
    options.episodes = data::EpisodeSelection::parse(std::to_string(a.episode));
    data::Dataset ds = data::load_dataset(a.from, options);
    const data::Episode& e = ds.episodes.at(0);
    std::string task;
    sim::EnvConfig config = sim::env_config_from_episode(e, &task);
    env = std::make_unique<sim::Env>(task, config);
    auto it = e.observations.find("states");
    TRAJCAT_CHECK(it != e.observations.end(), "{}: no states to start the replay from", e.where());
    env->set_state(std::vector<float>(it->second.row(0), it->second.row(0) + it->second.cols));
    states.push_back(env->state());
    for (int64_t t = 0; t < e.num_frames(); ++t) {
      sim::Action action;
      for (int i = 0; i < sim::kActionDim; ++i) action[i] = e.actions.at(t, i);
      env->step(action);
      states.push_back(env->state());
    }
    label = fmt::format("{} episode {} ({}, {:g} Hz)", a.from, a.episode, task, config.fs);
    return states;
  }
  TRAJCAT_CHECK(!a.task.empty(), "render: give --task (an expert rollout) or --from FILE.hdf5");
  sim::EnvConfig config;
  config.fs = a.fs;
  config.controller = a.sim.controller();
  env = std::make_unique<sim::Env>(a.task, config);
  std::unique_ptr<sim::Expert> expert =
      sim::make_expert(a.task, a.fs, config.controller, a.sim.expert());
  sim::Observation obs = env->reset(a.seed);
  expert->reset(a.seed);
  states.push_back(env->state());
  sim::StepResult step;
  do {
    step = env->step(expert->act(obs));
    obs = std::move(step.obs);
    states.push_back(env->state());
  } while (!step.done);
  label = fmt::format("{} seed {} at {:g} Hz: {} after {:.2f} s", a.task, a.seed, a.fs,
                      step.info.success ? "success" : "failure", step.info.time_s);
  return states;
}

void run(const RenderArgs& a) {
  TRAJCAT_CHECK(a.every >= 1, "--every {}: expected ≥ 1", a.every);
  const bool video = ends_with(a.out, ".mp4");
  const bool sheet = ends_with(a.out, ".png");
  TRAJCAT_CHECK(video || sheet || !fs::path(a.out).has_extension(),
                "--out '{}': expected a directory, FILE.png or FILE.mp4", a.out);
  TRAJCAT_CHECK(a.from.empty() || a.task.empty(),
                "render: give either --task (an expert rollout) or --from (a recorded episode)");
  if (video || sheet) {
    check_output({"--out", a.out, video ? FileKind::kMp4 : FileKind::kPng}, {a.from}, a.overwrite);
  } else {
    check_output_directory("--out", a.out, {a.from});
  }
  if (!video && !sheet) {
    std::error_code ec;
    fs::create_directories(a.out, ec);
    TRAJCAT_CHECK(fs::is_directory(a.out), "--out '{}': cannot create the frame directory", a.out);
  } else {
    fs::path parent = fs::path(a.out).parent_path();
    TRAJCAT_CHECK(parent.empty() || fs::is_directory(parent),
                  "--out '{}': directory '{}' does not exist", a.out, parent.string());
  }
  std::unique_ptr<sim::Env> env;
  std::string label;
  std::vector<std::vector<float>> states = rollout_states(a, env, label);
  const std::string camera = a.camera.empty() ? env->task().info().camera : a.camera;
  sim::OffscreenRenderer renderer(env->model(), a.width, a.height);
  auto frame = [&](size_t k) {
    env->set_state(states[k]);
    return renderer.render(env->data(), camera);
  };

  if (sheet) {
    TRAJCAT_CHECK(a.frames >= 1, "--frames {}: expected ≥ 1", a.frames);
    std::vector<sim::Image> images;
    for (int i = 0; i < a.frames; ++i) {
      size_t k = a.frames == 1 ? 0 : (states.size() - 1) * i / (a.frames - 1);
      images.push_back(frame(k));
    }
    const int columns = a.columns > 0 ? a.columns : std::min(a.frames, 4);
    sim::write_png(sim::tile_images(images, columns), a.out);
    fmt::print("{}: {} frame(s) from '{}' → {}\n", label, a.frames, camera, a.out);
    return;
  }
  const size_t count = (states.size() + a.every - 1) / a.every;
  ProgressLine progress("render", static_cast<int64_t>(count));
  std::unique_ptr<sim::VideoWriter> writer;
  if (video)
    writer = std::make_unique<sim::VideoWriter>(a.out, a.width, a.height, env->fs() / a.every);
  for (size_t i = 0; i < count; ++i) {
    sim::Image image = frame(i * a.every);
    if (writer) {
      writer->write(image);
    } else {
      sim::write_png(image, (fs::path(a.out) / fmt::format("frame_{:05d}.png", i)).string());
    }
    progress.update(static_cast<int64_t>(i + 1));
  }
  progress.finish();
  if (writer) writer->close();
  fmt::print("{}: {} frames from '{}' → {}\n", label, count, camera, a.out);
}

}  // namespace

void add_sim_render_command(CLI::App& sim) {
  auto a = std::make_shared<RenderArgs>();
  CLI::App* cmd = sim.add_subcommand(
      "render", "Render an expert rollout or a recorded episode offscreen (PNG frames, MP4)");
  cmd->add_option("--task", a->task, "task of the expert rollout");
  cmd->add_option("--fs", a->fs, "control rate in Hz")->capture_default_str()->check(rate_hz());
  cmd->add_option("--seed", a->seed, "episode seed")->capture_default_str();
  cmd->add_option("--out", a->out,
                  "DIR (one PNG per step), FILE.mp4 (video at the control rate) or FILE.png "
                  "(--frames evenly spaced frames in one image)")
      ->required();
  cmd->add_option(
      "--camera", a->camera,
      "agentview, eye_in_hand, perspective, sideview, shoulderview, topview (default: the "
      "task's)");
  cmd->add_option("--width", a->width, "pixels (≤ 1280)")
      ->capture_default_str()
      ->check(count(16, 1280));
  cmd->add_option("--height", a->height, "pixels (≤ 960)")
      ->capture_default_str()
      ->check(count(16, 960));
  cmd->add_option("--frames", a->frames, "FILE.png: number of frames, first to last")
      ->capture_default_str()
      ->check(count(1, 1000));
  cmd->add_option("--columns", a->columns, "FILE.png: frames per row (default min(frames, 4))")
      ->check(count(1, 1000));
  cmd->add_option("--every", a->every, "DIR / MP4: render every k-th step")
      ->capture_default_str()
      ->check(count());
  cmd->add_option("--from", a->from, "render a recorded episode of this .hdf5 instead");
  cmd->add_option("--episode", a->episode, "with --from: which episode")
      ->capture_default_str()
      ->check(count(0));
  add_overwrite_flag(*cmd, a->overwrite);
  a->sim.add_to(*cmd);
  cmd->callback([a] { run(*a); });
}

}  // namespace trajcat::cli
