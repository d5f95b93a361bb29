// The tokenizer commands end to end through the binary: train-tokenizer, info, encode,
// decode, eval-recon, and their errors.

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include <nlohmann/json.hpp>

#include "support/test_support.h"

namespace trajcat {
namespace {

namespace fs = std::filesystem;
using testing::run_command;
using testing::ScratchDir;

std::string trajcat(const std::string& args) { return testing::trajcat_binary() + " " + args; }

/// A tiny mixed-rate CSV dataset: two episodes of smooth 2-D motion at 20 Hz.
std::string write_csv(const ScratchDir& dir) {
  std::ofstream out(dir.file("demo.csv"));
  out << "episode,time,action_0,action_1\n";
  for (int e = 0; e < 3; ++e) {
    for (int t = 0; t < 50; ++t) {
      double s = t / 20.0;
      out << e << "," << s << "," << std::sin(s + e) << "," << std::cos(0.5 * s) * (1 + e) << "\n";
    }
  }
  return dir.file("demo.csv");
}

TEST(TokenizerCliTest, TrainInfoEncodeDecodeEval) {
  ScratchDir dir;
  std::string csv = write_csv(dir);
  std::string ckpt = dir.file("cat.ckpt");
  auto train = run_command(trajcat("train-tokenizer --data " + csv + " --out " + ckpt +
                                   " --preset tiny --fs-mix 10,20 --steps 12 --batch 4 "
                                   "--episodes 0-1 --val-episodes 2 --val-every 6 --threads 1"));
  ASSERT_EQ(train.exit_code, 0) << train.output;
  EXPECT_NE(train.output.find("held-out 10 Hz"), std::string::npos) << train.output;
  EXPECT_TRUE(fs::exists(dir.file("cat.metrics.jsonl")));

  auto info = run_command(trajcat("info " + ckpt));
  ASSERT_EQ(info.exit_code, 0) << info.output;
  EXPECT_NE(info.output.find("K = 4"), std::string::npos) << info.output;
  EXPECT_NE(info.output.find("12 steps"), std::string::npos) << info.output;
  EXPECT_NE(info.output.find("rates:        10, 20 Hz"), std::string::npos) << info.output;
  // The same command again writes the same tokenizer: info names it alike.
  auto again =
      run_command(trajcat("train-tokenizer --data " + csv + " --out " + dir.file("again.ckpt") +
                          " --preset tiny --fs-mix 10,20 --steps 12 --batch 4 "
                          "--episodes 0-1 --val-episodes 2 --val-every 6 --threads 1"));
  ASSERT_EQ(again.exit_code, 0) << again.output;
  const auto digest_of = [](const std::string& text) {
    const size_t at = text.find("model sha256: ");
    return at == std::string::npos ? std::string() : text.substr(at + 14, 64);
  };
  const std::string digest = digest_of(info.output);
  EXPECT_EQ(digest.find_first_not_of("0123456789abcdef"), std::string::npos) << info.output;
  EXPECT_EQ(digest.size(), 64u) << info.output;
  EXPECT_EQ(digest_of(run_command(trajcat("info " + dir.file("again.ckpt"))).output), digest);

  auto enc = run_command(trajcat("encode --ckpt " + ckpt + " --data " + csv +
                                 " --episodes 2 --out " + dir.file("z.json")));
  ASSERT_EQ(enc.exit_code, 0) << enc.output;
  std::ifstream zin(dir.file("z.json"));
  auto z = nlohmann::json::parse(zin);
  EXPECT_EQ(z["K"], 4);
  EXPECT_EQ(z["chunks"].size(), 3u);  // 50 steps at 20 Hz, window 20 steps, no overlap

  auto dec = run_command(trajcat("decode --ckpt " + ckpt + " --latents " + dir.file("z.json") +
                                 " --fs 40 --out " + dir.file("a.csv")));
  ASSERT_EQ(dec.exit_code, 0) << dec.output;
  std::ifstream ain(dir.file("a.csv"));
  int lines = 0;
  for (std::string l; std::getline(ain, l);) ++lines;
  EXPECT_EQ(lines, 1 + 3 * 40);  // header + 3 chunks × 40 steps at 40 Hz

  auto eval = run_command(trajcat("eval-recon --ckpt " + ckpt + " --data " + csv +
                                  " --episodes 2 --fs 10,15 --json " + dir.file("e.json")));
  ASSERT_EQ(eval.exit_code, 0) << eval.output;
  EXPECT_NE(eval.output.find("| 15 | no |"), std::string::npos) << eval.output;
  std::ifstream ein(dir.file("e.json"));
  auto e = nlohmann::json::parse(ein);
  EXPECT_EQ(e["results"].size(), 2u);
  EXPECT_EQ(e["results"][0]["dim_mse"].size(), 2u);
  EXPECT_TRUE(e["results"][0].contains("nmse_clipped"));

  // Fine-tuning from the checkpoint on other episodes (same action dimension).
  auto tune =
      run_command(trajcat("train-tokenizer --data " + csv + " --out " + dir.file("tuned.ckpt") +
                          " --init " + ckpt + " --episodes 2 --steps 2 --batch 4 --threads 1"));
  ASSERT_EQ(tune.exit_code, 0) << tune.output;
  auto tuned = run_command(trajcat("info " + dir.file("tuned.ckpt")));
  EXPECT_NE(tuned.output.find("K = 4"), std::string::npos) << tuned.output;
  // The default recipe's continuous range, not an empty list.
  EXPECT_NE(tuned.output.find("rates:        8-64 Hz, drawn log-uniformly per batch"),
            std::string::npos)
      << tuned.output;
  auto refused = run_command(trajcat("train-tokenizer --data " + csv + " --out " +
                                     dir.file("x.ckpt") + " --init " + ckpt + " --K 2 --steps 2"));
  EXPECT_NE(refused.exit_code, 0);
  EXPECT_NE(refused.output.find("--init"), std::string::npos) << refused.output;
}

TEST(TokenizerCliTest, BalanceFilesIsShownByInfoAndBadValuesAreRefused) {
  ScratchDir dir;
  const std::string csv = write_csv(dir);
  const std::string copy = dir.file("copy.csv");
  fs::copy_file(csv, copy);
  const std::string ckpt = dir.file("balanced.ckpt");
  auto train = run_command(trajcat("train-tokenizer --data " + csv + " " + copy + " --out " + ckpt +
                                   " --preset tiny --balance files --steps 2 --batch 4 "
                                   "--threads 1"));
  ASSERT_EQ(train.exit_code, 0) << train.output;
  auto info = run_command(trajcat("info " + ckpt));
  EXPECT_NE(info.output.find("(balanced: an equal share per file)"), std::string::npos)
      << info.output;
  auto bad = run_command(trajcat("train-tokenizer --data " + csv + " --out " +
                                 dir.file("bad.ckpt") + " --balance tasks --steps 2"));
  EXPECT_NE(bad.exit_code, 0);
  EXPECT_NE(bad.output.find("--balance"), std::string::npos) << bad.output;
  EXPECT_FALSE(fs::exists(dir.file("bad.ckpt")));
}

/// The last held-out NMSE at `fs` in a training metrics file (train-tokenizer's JSONL).
double last_validation_nmse(const std::string& metrics, double fs) {
  double nmse = -1;
  std::ifstream in(metrics);
  for (std::string line; std::getline(in, line);) {
    auto record = nlohmann::json::parse(line);
    if (!record.contains("val")) continue;
    for (const auto& r : record["val"]) {
      if (r["fs"].get<double>() == fs) nmse = r["nmse"].get<double>();
    }
  }
  return nmse;
}

TEST(TokenizerCliTest, EvalReconOfPerSecondDeltasMatchesTrainingValidation) {
  // Delta dimensions stored per second (the default): eval-recon must put the recorded per-step
  // deltas in the tokenizer's units before its normalizer, as training and its validation do.
  ScratchDir dir;
  const std::string demos = dir.file("lift.hdf5");  // OSC-style delta arm actions + gripper
  auto collect =
      run_command(trajcat("sim collect --task lift --fs 20 --episodes 3 --seed 0 --out " + demos));
  ASSERT_EQ(collect.exit_code, 0) << collect.output;
  std::string ckpt = dir.file("cat.ckpt");
  auto train = run_command(trajcat("train-tokenizer --data " + demos + " --out " + ckpt +
                                   " --preset tiny --fs-mix 20 --steps 12 --batch 4 "
                                   "--episodes 0-1 --val-episodes 2 --val-fs 20 --val-every 12 "
                                   "--threads 1"));
  ASSERT_EQ(train.exit_code, 0) << train.output;
  const double validation = last_validation_nmse(dir.file("cat.metrics.jsonl"), 20.0);
  ASSERT_GT(validation, 0.0);
  const std::string eval_args =
      "eval-recon --ckpt " + ckpt + " --data " + demos + " --episodes 2 --fs 20 --stride 10 ";
  auto eval = run_command(trajcat(eval_args + "--json " + dir.file("e.json")));
  ASSERT_EQ(eval.exit_code, 0) << eval.output;
  std::ifstream ein(dir.file("e.json"));
  const double measured = nlohmann::json::parse(ein)["results"][0]["nmse"].get<double>();
  EXPECT_NEAR(measured, validation, 1e-5 * validation) << eval.output;
  // With latent refinement the same windows reconstruct no worse.
  auto refined = run_command(trajcat(eval_args + "--refine-steps 10 --json " + dir.file("r.json")));
  ASSERT_EQ(refined.exit_code, 0) << refined.output;
  std::ifstream rin(dir.file("r.json"));
  const auto refined_report = nlohmann::json::parse(rin);
  EXPECT_EQ(refined_report["refine_steps"], 10);
  EXPECT_LE(refined_report["results"][0]["nmse"].get<double>(), measured * (1 + 1e-6));
}

TEST(TokenizerCliTest, ErrorsAreOneLineAndNonZero) {
  ScratchDir dir;
  std::string csv = write_csv(dir);
  auto missing = run_command(trajcat("info " + dir.file("none.ckpt")));
  EXPECT_NE(missing.exit_code, 0);
  EXPECT_NE(missing.output.find("none.ckpt"), std::string::npos) << missing.output;

  std::ofstream(dir.file("junk.ckpt")) << "not a checkpoint";
  auto junk = run_command(trajcat("info " + dir.file("junk.ckpt")));
  EXPECT_NE(junk.exit_code, 0);
  EXPECT_NE(junk.output.find("not a trajcat checkpoint"), std::string::npos) << junk.output;

  auto k0 = run_command(trajcat("train-tokenizer --data " + csv + " --out " + dir.file("c.ckpt") +
                                " --preset tiny --steps 2 --K 0"));
  EXPECT_NE(k0.exit_code, 0);
  EXPECT_NE(k0.output.find("--K: 0 is outside 1 to 1024"), std::string::npos) << k0.output;
  EXPECT_FALSE(fs::exists(dir.file("c.ckpt")));

  auto rate = run_command(trajcat("train-tokenizer --data " + csv + " --out " + dir.file("c.ckpt") +
                                  " --preset tiny --steps 2 --fs-mix 10,0"));
  EXPECT_NE(rate.exit_code, 0);
  EXPECT_NE(rate.output.find("--fs-mix"), std::string::npos) << rate.output;

  auto l2 = run_command(trajcat("train-tokenizer --data " + csv + " --out " + dir.file("c.ckpt") +
                                " --preset tiny --steps 2 --set latent_norm=none "
                                "--set dispersive_distance=l2"));
  EXPECT_NE(l2.exit_code, 0);
  EXPECT_NE(l2.output.find("unbounded"), std::string::npos) << l2.output;
}

}  // namespace
}  // namespace trajcat
