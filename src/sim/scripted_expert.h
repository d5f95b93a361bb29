#pragma once
// The machinery every task expert shares: a queue of timed motions (minimum-jerk moves, waits,
// gripper commands) planned in continuous time and tracked in closed loop, plus the sampled
// human-like variability. A task expert implements plan(): when the queue runs dry it looks at
// the observation and queues the next motions.

#include <deque>
#include <string>
#include <vector>

#include "sim/pose_math.h"
#include "trajcat/sim/expert.h"
#include "trajcat/sim/random.h"

namespace trajcat::sim {

class ScriptedExpert : public Expert {
 public:
  ScriptedExpert(double fs, const ControllerConfig& controller, const ExpertConfig& config);

  void reset(uint64_t seed) final;
  Action act(const Observation& obs) final;

 protected:
  /// Resets the task's phase machine (called from reset()).
  virtual void restart() = 0;
  /// Queues at least one motion; called whenever the queue is empty.
  virtual void plan(const Observation& obs) = 0;

  // ---- motions -------------------------------------------------------------------------
  /// Minimum-jerk move of the end effector to `goal` (m, world) and gripper yaw `yaw` (rad) at
  /// an average speed (m/s); done once within `tolerance` (m) after its nominal duration, or
  /// given up `patience` seconds later.
  void move(const Vec3& goal, double yaw, double speed, double tolerance = 0.004,
            double patience = 1.5);
  /// Like move(), but now and then (the "miss" probability) first goes to a point 8–20 mm off
  /// in the horizontal plane, then corrects.
  void move_with_miss(const Vec3& goal, double yaw, double speed, double tolerance = 0.003);
  /// Holds the last goal for `seconds`.
  void wait(double seconds);
  /// Sets the gripper command (-1 open … +1 closed) and holds still for `settle` seconds.
  void grip(double command, double settle);
  /// With probability `p` (and variability on), a pause of 0.1–0.6 s.
  void maybe_pause(double p = 0.25);

  // ---- composite motions ---------------------------------------------------------------
  /// Top-down grasp of a box-like object centred at `obj` with heading `obj_yaw` (period π/2):
  /// open if needed, hover, descend (with an occasional miss and correction), close. The pads
  /// close `grasp_dz` above the object's centre. Of the two grasp headings, the one that turns
  /// the palm's narrow side toward the nearest of `obstacles` (positions) is taken. The hand
  /// travels no lower than `clear_z` (end-effector height) until it is above the object.
  void queue_grasp(const Observation& obs, const Vec3& obj, double obj_yaw,
                   const std::vector<Vec3>& obstacles = {}, double grasp_dz = 0.004,
                   double clear_z = 0.0);
  /// Carries a held object (now at `obj`, heading `obj_yaw`) so that its centre comes to rest at
  /// `target` with heading `target_yaw` (period π/2), passing above `carry_z` (m, the object's
  /// centre), then releases it `drop` metres above the target and backs off upward.
  void queue_place(const Observation& obs, const Vec3& obj, double obj_yaw, const Vec3& target,
                   double target_yaw, double carry_z, double drop = 0.003);

  // ---- sampled variability --------------------------------------------------------------
  double transit_speed();   ///< free-space moves, m/s
  double approach_speed();  ///< the last centimetres before contact, m/s
  double grip_settle();     ///< how long a grasp closes before moving on, s
  /// `p` plus Gaussian noise (σ_xy, σ_z), clipped at 2.5 σ; nothing without variability.
  Vec3 jitter(const Vec3& p, double sigma_xy, double sigma_z);
  /// Uniform in [lo, hi) with variability, the midpoint without.
  double sample(double lo, double hi) {
    return variable() ? rng_.uniform(lo, hi) : 0.5 * (lo + hi);
  }
  Rng& rng() { return rng_; }
  bool variable() const { return config_.variability; }

  // ---- observation helpers --------------------------------------------------------------
  static Vec3 vec3(const Observation& obs, const std::string& name);
  static Quat quat(const Observation& obs, const std::string& name);
  static double scalar(const Observation& obs, const std::string& name, int index = 0);
  /// The gripper yaw closest to `current` that is `yaw` modulo `period` (square objects: π/2).
  static double closest_yaw(double yaw, double current, double period);
  /// A box of half size `half` (m), centred at `obj`, is held up by the hand at `eef`: at least
  /// 2 cm above its resting height, within 3 cm of the hand's height and horizontal position.
  static bool lifted_in_hand(const Vec3& eef, const Vec3& obj, double half);
  double time() const { return static_cast<double>(steps_) / fs_; }
  double gripper_command() const { return gripper_; }
  /// The yaw the queue will end at (the last queued goal's yaw).
  double planned_yaw() const { return last_yaw_; }
  /// Drops the queued motions (for re-planning after a failed grasp).
  void clear_motions() { queue_.clear(); }

 private:
  enum class Kind { kMove, kWait };
  struct Motion {
    Kind kind = Kind::kWait;
    Vec3 goal{};
    double yaw = 0;
    double speed = 0;
    double tolerance = 0;
    double patience = 0;
    double duration = 0;
    double gripper = -1;
    // set when the motion starts
    bool started = false;
    double t0 = 0;
    Vec3 start{};
    double start_yaw = 0;
  };

  void start(Motion& m, const Vec3& pos, double yaw);
  bool finished(const Motion& m, const Vec3& pos, double yaw) const;
  void reference(const Motion& m, double t, Vec3& pos, double& yaw) const;
  Vec3 tremor(double t) const;

  double fs_;
  ControllerConfig controller_;
  float speed_limit_ = 1.0f;  // largest |arm action| the controller's velocity limit allows
  ExpertConfig config_;
  Rng rng_{0};
  int64_t steps_ = 0;
  std::deque<Motion> queue_;
  double gripper_ = -1.0;         // command of the motion being tracked
  double queued_gripper_ = -1.0;  // command the next queued motion carries
  double last_yaw_ = 0;           // yaw of the last queued goal
  Vec3 ref_goal_{};               // where the last finished motion ended (held by waits)
  double ref_yaw_ = 0;
  bool have_ref_ = false;
  // tremor: per axis two sinusoids
  double tremor_amp_[3][2] = {};
  double tremor_freq_[3][2] = {};
  double tremor_phase_[3][2] = {};
};

}  // namespace trajcat::sim
