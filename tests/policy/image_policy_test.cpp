// Policies that see: camera crops as model input, the image encoder's shapes, a short training
// run from pixels whose loss falls, and the runtime and closed loop feeding rendered frames.

#include <gtest/gtest.h>

#include <cmath>
#include <set>

#include <ATen/ATen.h>
#include <nlohmann/json.hpp>

#include "support/test_support.h"
#include "trajcat/core/error.h"
#include "trajcat/data/dataset_io.h"
#include "trajcat/eval/closed_loop.h"
#include "trajcat/nn/trainer_scaffold.h"
#include "trajcat/policy/camera_input.h"
#include "trajcat/policy/image_encoder.h"
#include "trajcat/policy/policy.h"
#include "trajcat/policy/policy_checkpoint.h"
#include "trajcat/policy/policy_trainer.h"
#include "trajcat/sim/collect.h"
#include "trajcat/sim/env.h"

namespace trajcat::policy {
namespace {

using trajcat::testing::error_of;

/// Four lift demonstrations at 10 Hz with 32-pixel agentview and wrist frames, written once.
const std::string& camera_demos() {
  static testing::ScratchDir* dir = new testing::ScratchDir();
  static const std::string path = [] {
    sim::CollectOptions o;
    o.task = "lift";
    o.fs = 10;
    o.episodes = 4;
    o.cameras = {"agentview", "eye_in_hand"};
    o.image_size = 32;
    o.quiet = true;
    const std::string p = dir->file("lift-cameras.hdf5");
    data::save_dataset(sim::collect_demonstrations(o).dataset, p);
    return p;
  }();
  return path;
}

PolicyTrainOptions tiny_image_policy(const testing::ScratchDir& dir, const std::string& name) {
  PolicyTrainOptions o;
  o.data = {camera_demos()};
  o.out = dir.file(name);
  o.cameras = {"agentview", "eye_in_hand"};
  o.preset = "tiny";
  o.image_features = 8;
  o.steps = 80;
  o.batch = 16;
  o.lr = 2e-3;
  o.warmup = 5;
  o.threads = 1;
  o.quiet = true;
  o.checkpoint_every = 80;
  return o;
}

TEST(CameraInput, CropsAreInsideAndReproducible) {
  const CameraStream camera{"agentview_image", 10, 12, 3};
  const CropOffset centre = centre_crop(camera, 8);
  EXPECT_EQ(centre.top, 1);
  EXPECT_EQ(centre.left, 2);
  std::set<std::pair<int64_t, int64_t>> seen;
  for (int64_t row = 0; row < 200; ++row) {
    const CropOffset at = random_crop(camera, 8, 7, 3, row);
    EXPECT_GE(at.top, 0);
    EXPECT_LE(at.top, 2);
    EXPECT_GE(at.left, 0);
    EXPECT_LE(at.left, 4);
    const CropOffset again = random_crop(camera, 8, 7, 3, row);
    EXPECT_EQ(at.top, again.top);
    EXPECT_EQ(at.left, again.left);
    seen.insert({at.top, at.left});
  }
  EXPECT_EQ(seen.size(), 15u);  // every one of the 3 × 5 positions is drawn

  // Values are the frame's bytes / 255, row by row from the offset.
  std::vector<uint8_t> frame(10 * 12 * 3);
  for (size_t k = 0; k < frame.size(); ++k) frame[k] = static_cast<uint8_t>(k % 256);
  std::vector<float> out(8 * 8 * 3);
  crop_frame(frame.data(), camera, 8, {2, 3}, out.data());
  EXPECT_FLOAT_EQ(out[0], frame[(2 * 12 + 3) * 3] / 255.0f);
  EXPECT_FLOAT_EQ(out[8 * 3], frame[(3 * 12 + 3) * 3] / 255.0f);
  std::vector<float> values(frame.begin(), frame.end());
  values[5] = 300.0f;
  const std::string message = error_of([&] {
    crop_frame(values.data(), camera, 8, {0, 0}, out.data());
  });
  EXPECT_NE(message.find("agentview_image"), std::string::npos) << message;
}

TEST(ImageEncoder, ShapesAndKeypoints) {
  ImageEncoderOptions options;
  options.crop = 24;
  options.features = 8;
  options.d_model = 16;
  ImageEncoder encoder = nn::build_seeded(3, [&] { return ImageEncoder(options); });
  const at::Tensor pixels = at::rand({5, 24 * 24 * 3});
  EXPECT_EQ(encoder->forward(pixels).sizes().vec(), (std::vector<int64_t>{5, 16}));
  const at::Tensor keypoints = encoder->keypoints(pixels);
  EXPECT_EQ(keypoints.sizes().vec(), (std::vector<int64_t>{5, 8}));
  EXPECT_LE(keypoints.abs().max().item<float>(), 1.0f);
  // Gradients reach the first convolution.
  encoder->forward(pixels).sum().backward();
  double grad = 0;
  for (const auto& p : encoder->parameters()) grad += p.grad().abs().sum().item<double>();
  EXPECT_GT(grad, 0.0);
  EXPECT_THROW(encoder->forward(at::rand({2, 10})), Error);
}

TEST(ImagePolicy, TrainsFromPixelsAndActsOnRenderedFrames) {
  testing::ScratchDir dir;
  const PolicyTrainOptions o = tiny_image_policy(dir, "image.ckpt");
  const PolicyTrainResult r = train_policy(o);
  const std::vector<double> loss = testing::jsonl_numbers(r.metrics_path, "loss");
  ASSERT_EQ(loss.size(), 80u);
  EXPECT_LT(testing::mean_of(loss, 60, 80), 0.8 * testing::mean_of(loss, 0, 20));

  Policy policy = Policy::load(o.out, 0);
  const PolicyConfig& c = policy.config();
  ASSERT_EQ(c.cameras.size(), 2u);
  EXPECT_EQ(c.cameras[0].name, "agentview_image");
  EXPECT_EQ(c.image_crop, 29);        // 90 % of 32
  for (const ObsStream& s : c.obs) {  // proprioception only: no object pose
    EXPECT_EQ(s.name.find("cube"), std::string::npos) << s.name;
  }
  EXPECT_EQ(PolicyConfig::from_json(c.to_json()).to_json(), c.to_json());

  sim::EnvConfig ec;
  ec.fs = 10;
  ec.cameras = {"agentview", "eye_in_hand"};
  ec.image_size = 32;
  sim::Env env("lift", ec);
  ObservationMap obs = env.reset(0);
  const std::string missing = error_of([&] { policy.act(obs, 10); });
  EXPECT_NE(missing.find("agentview_image"), std::string::npos) << missing;
  for (const auto& [camera, image] : env.camera_images()) {
    obs[camera + "_image"] = frame_values(image.rgb);
  }
  const data::Array2f chunk = policy.act(obs, 10);
  EXPECT_EQ(chunk.rows, 10);
  EXPECT_EQ(chunk.cols, 7);
  for (float v : chunk.values) EXPECT_TRUE(std::isfinite(v));
  obs["eye_in_hand_image"].pop_back();
  EXPECT_THROW(policy.act(obs, 10), Error);
}

TEST(ImagePolicy, ClosedLoopRendersTheCamerasThePolicySees) {
  testing::ScratchDir dir;
  PolicyTrainOptions o = tiny_image_policy(dir, "image.ckpt");
  o.steps = 5;
  o.checkpoint_every = 5;
  train_policy(o);
  Policy policy = Policy::load(o.out, 0);
  eval::ClosedLoopOptions e;
  e.task = "lift";
  e.fs = 10;
  e.episodes = 1;
  e.time_limit_s = 2.0;
  e.quiet = true;
  const eval::ClosedLoopOptions seen = eval::with_policy_cameras(policy.config(), e);
  EXPECT_EQ(seen.cameras, (std::vector<std::string>{"agentview", "eye_in_hand"}));
  EXPECT_EQ(seen.image_size, 32);
  const eval::ClosedLoopReport report = eval::evaluate_policy(policy, e);
  ASSERT_EQ(report.outcomes.size(), 1u);
  EXPECT_EQ(report.outcomes[0].failure == "sim_error", false) << report.outcomes[0].error;
  EXPECT_EQ(report.outcomes[0].predictions, 4);  // 20 steps, 5 per prediction
}

// Pretrained encoders: a policy starts from another's camera encoders (by camera name).
TEST(ImagePolicy, EncodersStartFromAPretrainedPolicy) {
  testing::ScratchDir dir;
  PolicyTrainOptions first = tiny_image_policy(dir, "first.ckpt");
  first.steps = 10;
  first.checkpoint_every = 10;
  train_policy(first);
  PolicyTrainOptions second = tiny_image_policy(dir, "second.ckpt");
  second.cameras = {"eye_in_hand"};  // one of the two cameras, now camera 0
  second.init_encoders = first.out;
  second.steps = 1;
  second.lr = 1e-12;  // the weights stay where they started
  second.lr_min = 0;
  second.weight_decay = 0;
  second.seed = 9;
  train_policy(second);
  LoadedPolicy a = load_policy_checkpoint(first.out);
  LoadedPolicy b = load_policy_checkpoint(second.out);
  auto pa = a.model->image_encoder(1)->named_parameters();
  for (const auto& p : b.model->image_encoder(0)->named_parameters()) {
    EXPECT_TRUE(at::allclose(p.value(), pa[p.key()], 1e-6, 1e-7)) << p.key();
  }
  PolicyTrainOptions wide = second;
  wide.image_features = 16;  // another encoder width
  const std::string message = error_of([&] { train_policy(wide); });
  EXPECT_NE(message.find("--init-encoders"), std::string::npos) << message;
  EXPECT_NE(message.find("width 8"), std::string::npos) << message;
}

TEST(ImagePolicy, MistakesAreNamed) {
  testing::ScratchDir dir;
  PolicyTrainOptions o = tiny_image_policy(dir, "bad.ckpt");
  o.cameras = {"frontview"};
  std::string message = error_of([&] { train_policy(o); });
  EXPECT_NE(message.find("no camera stream 'frontview'"), std::string::npos) << message;
  EXPECT_NE(message.find("agentview_image"), std::string::npos) << message;
  o.cameras = {"agentview"};
  o.image_crop = 40;  // larger than the 32-pixel frames
  message = error_of([&] { train_policy(o); });
  EXPECT_NE(message.find("image crop 40"), std::string::npos) << message;
  o.image_crop = -1;
  o.image_features = 7;
  EXPECT_THROW(train_policy(o), Error);
}

}  // namespace
}  // namespace trajcat::policy
