#include "trajcat/sim/env.h"

#include <algorithm>
#include <cmath>

#include <fmt/ranges.h>

#include "sim/pose_math.h"
#include "trajcat/core/error.h"

namespace trajcat::sim {
namespace {

constexpr uint64_t kSceneStream = 1;

std::vector<float> to_floats(const double* values, int n) {
  return std::vector<float>(values, values + n);
}

}  // namespace

Env::Env(const std::string& task, EnvConfig config)
    : task_(make_task(task)), config_(std::move(config)) {
  TRAJCAT_CHECK(config_.time_limit_s >= 0 && std::isfinite(config_.time_limit_s),
                "time limit {} s: expected a finite number ≥ 0 (0 = the task's own)",
                config_.time_limit_s);
  TRAJCAT_CHECK(config_.joint_init_noise >= 0, "joint_init_noise {} rad must be ≥ 0",
                config_.joint_init_noise);
  model_ = compile_mjcf(scene_mjcf(task_->info().name, task_->scene()), task_->info().name);
  data_ = make_data(model_.get());
  controller_ = std::make_unique<DeltaEeController>(model_.get(), config_.controller, config_.fs);
  task_->bind(model_.get());
  check_cameras();
  reset(0);
}

void Env::check_cameras() const {
  const mjModel* m = model_.get();
  TRAJCAT_CHECK(config_.cameras.empty() ||
                    (config_.image_size >= 8 && config_.image_size <= m->vis.global.offheight &&
                     config_.image_size <= m->vis.global.offwidth),
                "image size {}: expected 8..{} pixels", config_.image_size,
                std::min(m->vis.global.offwidth, m->vis.global.offheight));
  for (const std::string& camera : config_.cameras) {
    if (mj_name2id(m, mjOBJ_CAMERA, camera.c_str()) >= 0) continue;
    fail("task '{}' has no camera '{}' (cameras: {})", task_->info().name, camera,
         fmt::format("{}", fmt::join(camera_names(), ", ")));
  }
}

std::vector<std::string> Env::camera_names() const {
  std::vector<std::string> names;
  for (int i = 0; i < model_->ncam; ++i)
    names.emplace_back(mj_id2name(model_.get(), mjOBJ_CAMERA, i));
  return names;
}

std::map<std::string, Image> Env::camera_images() {
  std::map<std::string, Image> images;
  if (config_.cameras.empty()) return images;
  if (!renderer_) {
    renderer_ = std::make_unique<OffscreenRenderer>(
        model_.get(), config_.image_size, config_.image_size, RenderQuality::observation());
  }
  for (const std::string& camera : config_.cameras) {
    images[camera] = renderer_->render(data_.get(), camera);
  }
  return images;
}

double Env::time_limit_s() const {
  return config_.time_limit_s > 0 ? config_.time_limit_s : task_->info().time_limit_s;
}

int64_t Env::max_steps() const {
  return static_cast<int64_t>(std::ceil(time_limit_s() * config_.fs - 1e-9));
}

Observation Env::reset(uint64_t seed) {
  mjModel* m = model_.get();
  mjData* d = data_.get();
  mj_resetData(m, d);
  Rng rng(seed, kSceneStream);
  const RobotIndex& robot = controller_->robot();
  for (int i = 0; i < kArmDof; ++i) {
    double q = kHomePosture[i] + config_.joint_init_noise * rng.normal();
    d->qpos[robot.qpos[i]] = std::clamp(q, robot.lower[i] + 0.05, robot.upper[i] - 0.05);
  }
  for (int i = 0; i < 2; ++i) d->qpos[robot.finger_qpos[i]] = kFingerTravel;
  task_->randomize(d, rng);
  set_state(state());  // float32-rounded, exactly what a file records
  return observe();
}

int64_t Env::state_dim() const {
  return model_->nq + model_->nv + model_->na + task_->num_parameters();
}

std::vector<float> Env::state() const {
  const mjModel* m = model_.get();
  const mjData* d = data_.get();
  std::vector<float> s;
  s.reserve(static_cast<size_t>(state_dim()));
  s.insert(s.end(), d->qpos, d->qpos + m->nq);
  s.insert(s.end(), d->qvel, d->qvel + m->nv);
  s.insert(s.end(), d->act, d->act + m->na);
  std::vector<double> params = task_->parameters();
  s.insert(s.end(), params.begin(), params.end());
  return s;
}

void Env::set_state(const std::vector<float>& state) {
  const mjModel* m = model_.get();
  mjData* d = data_.get();
  TRAJCAT_CHECK(
      static_cast<int64_t>(state.size()) == state_dim(),
      "task '{}': state has {} values, expected {} (qpos {} + qvel {} + act {} + task {})",
      task_->info().name, state.size(), state_dim(), m->nq, m->nv, m->na, task_->num_parameters());
  for (float v : state) {
    TRAJCAT_CHECK(std::isfinite(v), "task '{}': state holds a non-finite value {}",
                  task_->info().name, v);
  }
  mj_resetData(m, d);
  auto it = state.begin();
  std::copy(it, it + m->nq, d->qpos);
  it += m->nq;
  std::copy(it, it + m->nv, d->qvel);
  it += m->nv;
  std::copy(it, it + m->na, d->act);
  it += m->na;
  task_->set_parameters(std::vector<double>(it, state.end()));
  controller_->hold(d);
  mj_forward(m, d);
  step_ = 0;
  clipped_total_ = 0;
  speed_clipped_total_ = 0;
}

Observation Env::observe() const {
  const mjData* d = data_.get();
  const RobotIndex& robot = controller_->robot();
  Observation obs;
  const int site = robot.eef_site;
  obs["eef_pos"] = to_floats(d->site_xpos + 3 * site, 3);
  Quat q = quat_from_mat(d->site_xmat + 9 * site);
  obs["eef_quat"] = to_floats(q.data(), 4);
  obs["gripper_opening"] = {static_cast<float>(robot.gripper_opening(d))};
  std::vector<float>& joint_pos = obs["joint_pos"];
  std::vector<float>& joint_vel = obs["joint_vel"];
  for (int i = 0; i < kArmDof; ++i) {
    joint_pos.push_back(static_cast<float>(d->qpos[robot.qpos[i]]));
    joint_vel.push_back(static_cast<float>(d->qvel[robot.dof[i]]));
  }
  task_->observe(d, obs);
  return obs;
}

bool Env::success() const { return task_->success(data_.get()); }

StepResult Env::step(const Action& action) {
  std::array<double, kActionDim> clipped{};
  int n_clipped = 0;
  int n_speed_clipped = 0;
  const double speed_limit = controller_->speed_limit();
  for (int i = 0; i < kActionDim; ++i) {
    TRAJCAT_CHECK(std::isfinite(action[i]),
                  "task '{}' step {}: action component {} ({}) is {}; expected a finite number "
                  "in [-1, 1]",
                  task_->info().name, step_, i, kActionNames[i], action[i]);
    double a = action[i];
    if (a < -1.0 || a > 1.0) {
      ++n_clipped;
      a = std::clamp(a, -1.0, 1.0);
    }
    if (i < 6) {
      // Counted beyond float32 rounding of the limit (0.2f is 0.2 + 3e-9, not a clip).
      if (std::fabs(a) > speed_limit * (1.0 + 1e-6)) ++n_speed_clipped;
      a = std::clamp(a, -speed_limit, speed_limit);
    }
    clipped[i] = a;
  }
  controller_->step(data_.get(), clipped);
  ++step_;
  clipped_total_ += n_clipped;
  speed_clipped_total_ += n_speed_clipped;

  StepResult result;
  result.info.success = success();
  result.info.time_limit = step_ >= max_steps();
  result.info.clipped = n_clipped;
  result.info.clipped_total = clipped_total_;
  result.info.speed_clipped = n_speed_clipped;
  result.info.speed_clipped_total = speed_clipped_total_;
  result.info.step = step_;
  result.info.time_s = static_cast<double>(step_) / config_.fs;
  result.reward = result.info.success ? 1.0 : 0.0;
  result.done = (config_.terminate_on_success && result.info.success) || result.info.time_limit;
  result.obs = observe();
  return result;
}

nlohmann::json Env::env_args() const {
  nlohmann::json controller = config_.controller;
  controller["control_delta"] = true;
  // Derived, for readers of the file: d_max, the per-step displacement of an arm action of 1.
  controller["max_step_linear"] = controller_->max_step_linear();
  controller["max_step_angular"] = controller_->max_step_angular();
  controller["action_names"] = std::vector<std::string>(kActionNames.begin(), kActionNames.end());
  // "type" is robomimic's EnvType::GYM_TYPE (2), the one for an env made by name: robomimic's
  // dataset code reads the file, and "simulator" tells trajcat (replay) whose env it is.
  return {{"env_name", task_->info().name},
          {"type", 2},
          {"simulator", "trajcat.sim"},
          {"env_kwargs",
           {{"control_freq", config_.fs},
            {"physics_timestep", model_->opt.timestep},
            {"substeps", controller_->substeps()},
            {"time_limit_s", time_limit_s()},
            {"terminate_on_success", config_.terminate_on_success},
            {"joint_init_noise", config_.joint_init_noise},
            {"controller_configs", controller},
            {"camera_names", config_.cameras},
            {"camera_heights", config_.image_size},
            {"camera_widths", config_.image_size},
            {"state_layout",
             {{"qpos", model_->nq},
              {"qvel", model_->nv},
              {"act", model_->na},
              {"task", task_->num_parameters()}}}}}};
}

}  // namespace trajcat::sim
