// The scaffold both trainers share: resume checks, parameter copy, optimizer state, the loop's
// bookkeeping (metrics file, cadence). The trainers' own resume tests cover it end to end.
#include "trajcat/nn/trainer_scaffold.h"

#include <gtest/gtest.h>

#include <fstream>

#include <torch/nn/modules/linear.h>

#include "support/test_support.h"
#include "trajcat/nn/archive.h"

namespace trajcat::nn {
namespace {

using nlohmann::json;
using testing::error_of;

json training_section() {
  return {{"identity", {{"data", {"a.hdf5"}}}}, {"step", 500}, {"sampler_state", "123 456"}};
}

TEST(TrainerScaffoldTest, ResumeChecksIdentityConfigAndState) {
  const json config = {{"d_model", 32}};
  const ResumePoint point =
      check_resume("run.ckpt", training_section(), {{"data", {"a.hdf5"}}}, config, config);
  EXPECT_EQ(point.step, 500);
  EXPECT_EQ(point.sampler_state, "123 456");

  std::string e = error_of([&] {
    check_resume("run.ckpt", training_section(), {{"data", {"b"}}}, config, config);
  });
  EXPECT_NE(e.find("'run.ckpt' was trained with other data or settings"), std::string::npos) << e;
  EXPECT_NE(e.find("(data [\"a.hdf5\"] then, [\"b\"] now)"), std::string::npos) << e;
  e = error_of([&] {
    check_resume("run.ckpt", training_section(), {{"data", {"a.hdf5"}}, {"seed", 1}}, config,
                 config);
  });
  EXPECT_NE(e.find("(seed absent then, 1 now)"), std::string::npos) << e;
  e = error_of([&] {
    check_resume("run.ckpt", training_section(), {{"data", {"a.hdf5"}}}, config,
                 json{{"d_model", 64}});
  });
  EXPECT_NE(e.find("'run.ckpt' has another model config"), std::string::npos) << e;
  json no_step = training_section();
  no_step.erase("step");
  e = error_of([&] { check_resume("run.ckpt", no_step, {{"data", {"a.hdf5"}}}, config, config); });
  EXPECT_NE(e.find("--resume: 'run.ckpt': training section"), std::string::npos) << e;
  e = error_of([&] { check_resume("run.ckpt", json(), json::object(), config, config); });
  EXPECT_NE(e.find("other data or settings"), std::string::npos) << e;
}

TEST(TrainerScaffoldTest, CopiesParametersAndRefusesAnotherShape) {
  torch::nn::Linear a(3, 2), b(3, 2), c(4, 2);
  copy_parameters(*a, *b);
  EXPECT_TRUE(a->weight.equal(b->weight));
  EXPECT_TRUE(a->bias.equal(b->bias));
  const std::string e = error_of([&] { copy_parameters(*a, *c); });
  EXPECT_NE(e.find("'weight' is missing or has another shape"), std::string::npos) << e;
}

TEST(TrainerScaffoldTest, WeightAverageMovesTowardTheModelByOneMinusDecay) {
  EXPECT_DOUBLE_EQ(average_decay(0.999, 0), 0.1);  // (1 + 0) / (10 + 0): follows early
  EXPECT_DOUBLE_EQ(average_decay(0.999, 90), 0.91);
  EXPECT_DOUBLE_EQ(average_decay(0.999, 1000000), 0.999);  // settles at the decay
  EXPECT_DOUBLE_EQ(average_decay(0.0, 5), 0.0);

  torch::NoGradGuard no_grad;
  torch::nn::Linear model(3, 2), average(3, 2), other(4, 2);
  model->weight.fill_(1.0);
  model->bias.fill_(-2.0);
  average->weight.fill_(5.0);
  average->bias.fill_(2.0);
  update_parameter_average(*model, *average, 0.75);
  EXPECT_TRUE(average->weight.allclose(torch::full({2, 3}, 4.0)));  // 0.75·5 + 0.25·1
  EXPECT_TRUE(average->bias.allclose(torch::full({2}, 1.0)));       // 0.75·2 − 0.25·2
  EXPECT_TRUE(model->weight.allclose(torch::ones({2, 3})));         // the model is untouched
  update_parameter_average(*model, *average, 0.0);                  // decay 0: a copy
  EXPECT_TRUE(average->weight.equal(model->weight));
  const std::string e = error_of([&] { update_parameter_average(*other, *average, 0.5); });
  EXPECT_NE(e.find("'weight' is missing or has another shape"), std::string::npos) << e;
}

TEST(TrainerScaffoldTest, OptimizerStateRoundTripsAndMissingStateIsAnError) {
  torch::nn::Linear model(3, 2);
  torch::optim::AdamW optimizer(model->parameters(), torch::optim::AdamWOptions(1e-3));
  model->forward(torch::ones({1, 3})).sum().backward();
  optimizer.step();
  set_learning_rate(optimizer, 5e-4);
  EXPECT_DOUBLE_EQ(
      static_cast<torch::optim::AdamWOptions&>(optimizer.param_groups()[0].options()).lr(), 5e-4);
  const std::string state = archive_bytes(optimizer);
  torch::optim::AdamW restored(model->parameters(), torch::optim::AdamWOptions(1e-3));
  load_optimizer_state(state, restored, "run.ckpt");
  EXPECT_EQ(restored.state().size(), optimizer.state().size());
  std::string e = error_of([&] { load_optimizer_state(std::nullopt, restored, "run.ckpt"); });
  EXPECT_NE(e.find("'run.ckpt' holds no optimizer state"), std::string::npos) << e;
  e = error_of([&] { load_optimizer_state(std::string("junk"), restored, "run.ckpt"); });
  EXPECT_NE(e.find("run.ckpt"), std::string::npos) << e;
}

TEST(TrainerScaffoldTest, LoopStopsAtStopAtAndCheckpointsOnItsCadence) {
  testing::ScratchDir dir;
  const std::string ckpt = dir.file("run.ckpt");
  EXPECT_EQ(metrics_path_for(ckpt), dir.file("run.metrics.jsonl"));
  {
    TrainingLoop loop({"test", ckpt, 10, 7, 3, false, 0, true, true});
    EXPECT_EQ(loop.last(), 7);
    EXPECT_TRUE(loop.checkpoint_due(3));
    EXPECT_FALSE(loop.checkpoint_due(4));
    EXPECT_TRUE(loop.checkpoint_due(7));  // the last step of the run
    for (int64_t step = 1; step <= loop.last(); ++step) loop.log(step, {{"step", step}}, {});
    loop.finish();
  }
  // Resumed from step 6 (its last checkpoint): the line of step 7 is dropped before replay.
  TrainingLoop resumed({"test", ckpt, 10, 0, 3, true, 6, true, true});
  EXPECT_EQ(resumed.last(), 10);
  for (int64_t step = 7; step <= 10; ++step) resumed.log(step, {{"step", step}}, {});
  std::ifstream in(resumed.metrics_path());
  int64_t lines = 0, previous = 0;
  for (std::string line; std::getline(in, line); ++lines) {
    const int64_t step = json::parse(line)["step"].get<int64_t>();
    EXPECT_EQ(step, previous + 1);
    previous = step;
  }
  EXPECT_EQ(lines, 10);
  // A rank that does not write leaves no file.
  TrainingLoop silent({"test", dir.file("other.ckpt"), 10, 0, 3, false, 0, true, false});
  silent.log(1, {{"step", 1}}, {});
  EXPECT_FALSE(std::ifstream(silent.metrics_path()).good());
}

}  // namespace
}  // namespace trajcat::nn
