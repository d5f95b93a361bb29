#pragma once
// A tiny raw lift policy, trained once per test binary (6 expert demonstrations at 10 Hz,
// 30 steps): enough for the server to load and answer, not to succeed.
#include <string>

#include "support/test_support.h"
#include "trajcat/data/dataset_io.h"
#include "trajcat/policy/policy_trainer.h"
#include "trajcat/sim/collect.h"

namespace trajcat::serve::testing {

inline const std::string& tiny_policy() {
  static ::trajcat::testing::ScratchDir* dir = new ::trajcat::testing::ScratchDir();
  static const std::string path = [] {
    sim::CollectOptions c;
    c.task = "lift";
    c.fs = 10;
    c.episodes = 6;
    c.quiet = true;
    const std::string demos = dir->file("lift-10hz.hdf5");
    data::save_dataset(sim::collect_demonstrations(c).dataset, demos);
    policy::PolicyTrainOptions o;
    o.data = {demos};
    o.out = dir->file("raw.ckpt");
    o.preset = "tiny";
    o.steps = 30;
    o.batch = 16;
    o.threads = 1;
    o.quiet = true;
    policy::train_policy(o);
    return o.out;
  }();
  return path;
}

}  // namespace trajcat::serve::testing
