// Expert for stack / stack3: for each (upper, lower) pair, bottom first, pick the upper block,
// carry it over the lower one, align the headings, lower it on and let go; re-pick whenever a
// grasp or a placement fails.

#include <algorithm>
#include <cmath>
#include <string>
#include <utility>
#include <vector>

#include "sim/experts.h"
#include "sim/scripted_expert.h"

namespace trajcat::sim {
namespace {

struct Block {
  std::string name;
  double half;
};

class StackExpert final : public ScriptedExpert {
 public:
  StackExpert(int blocks, double fs, const ControllerConfig& c, const ExpertConfig& e)
      : ScriptedExpert(fs, c, e) {
    const Block a{"cube_a", 0.02}, b{"cube_b", 0.025}, cc{"cube_c", 0.03};
    if (blocks == 2) {
      pairs_ = {{a, b}};
    } else {
      pairs_ = {{b, cc}, {a, b}};
    }
  }

 protected:
  void restart() override {
    phase_ = Phase::kPick;
    level_ = 0;
    attempts_ = 0;
  }

  void plan(const Observation& obs) override {
    if (phase_ == Phase::kPick || level_ >= static_cast<int>(pairs_.size())) {
      // A lower level may have been knocked over: rebuild from the lowest broken pair.
      for (int i = 0; i < std::min<int>(level_, pairs_.size()); ++i) {
        if (!resting(obs, i)) {
          level_ = i;
          phase_ = Phase::kPick;
          break;
        }
      }
    }
    if (level_ >= static_cast<int>(pairs_.size())) {
      wait(0.5);  // done; the episode ends on success
      return;
    }
    const Block& upper = pairs_[level_].first;
    const Block& lower = pairs_[level_].second;
    const Vec3 up = vec3(obs, upper.name + "_pos");
    const Vec3 low = vec3(obs, lower.name + "_pos");
    const Vec3 eef = vec3(obs, "eef_pos");
    switch (phase_) {
      case Phase::kPick: {
        std::vector<Vec3> others;
        for (const auto& [u, l] : pairs_) {
          for (const Block* b : {&u, &l}) {
            if (b->name != upper.name) others.push_back(vec3(obs, b->name + "_pos"));
          }
        }
        queue_grasp(obs, up, box_yaw(quat(obs, upper.name + "_quat")), others, 0.004,
                    tower_top(obs) + 0.05);
        phase_ = Phase::kLift;
        break;
      }
      case Phase::kLift:
        move({eef[0], eef[1], eef[2] + sample(0.04, 0.07)}, planned_yaw(), approach_speed() * 2,
             0.01);
        phase_ = Phase::kCarry;
        break;
      case Phase::kCarry: {
        if (!lifted_in_hand(eef, up, upper.half)) {
          retry();
          break;
        }
        const Vec3 target = {low[0], low[1], low[2] + lower.half + upper.half};
        const double clearance = tower_top(obs) + upper.half + sample(0.04, 0.06);
        queue_place(obs, up, box_yaw(quat(obs, upper.name + "_quat")), target,
                    box_yaw(quat(obs, lower.name + "_quat")), clearance);
        phase_ = Phase::kCheck;
        break;
      }
      case Phase::kCheck: {
        if (resting(obs, level_)) {
          ++level_;
          attempts_ = 0;
          phase_ = Phase::kPick;
          wait(sample(0.05, 0.4));
        } else {
          retry();
        }
        break;
      }
    }
  }

 private:
  enum class Phase { kPick, kLift, kCarry, kCheck };

  void retry() {
    ++attempts_;
    grip(-1, 0.3);
    phase_ = Phase::kPick;
  }

  /// Pair `level`'s upper block sits centred on its lower block.
  bool resting(const Observation& obs, int level) const {
    const Block& upper = pairs_[level].first;
    const Block& lower = pairs_[level].second;
    const Vec3 up = vec3(obs, upper.name + "_pos");
    const Vec3 low = vec3(obs, lower.name + "_pos");
    const double dz = up[2] - low[2] - lower.half - upper.half;
    return std::hypot(up[0] - low[0], up[1] - low[1]) < 0.6 * lower.half && std::fabs(dz) < 0.005;
  }

  /// Highest block top on the table (m).
  double tower_top(const Observation& obs) const {
    double top = 0;
    for (const auto& [u, l] : pairs_) {
      for (const Block* b : {&u, &l}) {
        top = std::max(top, static_cast<double>(vec3(obs, b->name + "_pos")[2]) + b->half);
      }
    }
    return top;
  }

  std::vector<std::pair<Block, Block>> pairs_;
  Phase phase_ = Phase::kPick;
  int level_ = 0;
  int attempts_ = 0;
};

}  // namespace

std::unique_ptr<Expert> make_stack_expert(int blocks, double fs, const ControllerConfig& c,
                                          const ExpertConfig& e) {
  return std::make_unique<StackExpert>(blocks, fs, c, e);
}

}  // namespace trajcat::sim
