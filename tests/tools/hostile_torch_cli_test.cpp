// Issue 17 for the training and evaluation commands: outputs that would overwrite an input,
// windows that cannot fit in memory, impossible strides and thread counts. Every case is
// refused before any work: exit 1, one line, the input byte-identical, nothing left behind.

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include "support/test_support.h"
#include "trajcat/core/atomic_file.h"

namespace trajcat {
namespace {

namespace fs = std::filesystem;
using testing::run_command;
using testing::ScratchDir;

std::string trajcat(const std::string& args) {
  return "OMP_WAIT_POLICY=passive " + testing::trajcat_binary() + " " + args;
}

int count_lines(const std::string& text) {
  int n = 0;
  for (char c : text) n += c == '\n';
  return n;
}

void expect_clean_error(const std::string& args, const std::string& needle) {
  auto r = run_command(trajcat(args));
  EXPECT_EQ(r.exit_code, 1) << args << "\n" << r.output;
  EXPECT_EQ(count_lines(r.output), 1) << args << "\n" << r.output;
  EXPECT_EQ(r.output.rfind("trajcat: error: ", 0), 0u) << args << "\n" << r.output;
  EXPECT_LT(r.output.size(), 340u) << args << "\n" << r.output;
  EXPECT_NE(r.output.find(needle), std::string::npos)
      << args << "\nexpected '" << needle << "' in: " << r.output;
}

std::string make_dataset(const ScratchDir& dir) {
  std::ofstream csv(dir.file("src.csv"));
  csv << "time,action_0,action_1\n";
  for (int t = 0; t < 40; ++t) csv << t * 0.05 << "," << t * 0.01 << "," << -t * 0.02 << "\n";
  csv.close();
  const std::string x = dir.file("x.hdf5");
  auto r = run_command(trajcat("convert " + dir.file("src.csv") + " " + x));
  EXPECT_EQ(r.exit_code, 0) << r.output;
  return x;
}

TEST(HostileTorchCliTest, AnUnusableDeviceIsRefusedBeforeAnyWork) {
  ScratchDir dir;
  const std::string x = make_dataset(dir);
  const std::string out = dir.file("out.ckpt");
  // cuda:99: no CUDA in a CPU-only libtorch, fewer devices than that where there is.
  for (const std::string device : {"gpu", "cuda:99"}) {
    const std::string needle = device == "gpu" ? "not a device" : "CUDA";
    expect_clean_error("train-tokenizer --data " + x + " --out " + out + " --device " + device,
                       needle);
    expect_clean_error(
        "train-policy --data " + x + " --out " + out + " --repr raw --device " + device, needle);
    expect_clean_error("encode --ckpt " + out + " --data " + x + " --out " + dir.file("z.json") +
                           " --device " + device,
                       needle);
    expect_clean_error("eval --policy " + out + " --task lift --device " + device, needle);
  }
  EXPECT_FALSE(fs::exists(out));
  EXPECT_FALSE(fs::exists(dir.file("out.metrics.jsonl")));
}

TEST(HostileTorchCliTest, TrainingNeverWritesOverItsData) {
  ScratchDir dir;
  const std::string x = make_dataset(dir);
  const std::string before = read_file(x);
  expect_clean_error("train-tokenizer --data " + x + " --out " + x + " --steps 1", "is the input");
  expect_clean_error("train-policy --data " + x + " --out " + x + " --repr raw --steps 1",
                     "is the input");
  EXPECT_EQ(read_file(x), before);
  EXPECT_FALSE(fs::exists(dir.file("x.metrics.jsonl")));
}

TEST(HostileTorchCliTest, EvaluationNeverWritesOverTheCheckpoint) {
  ScratchDir dir;
  const std::string x = make_dataset(dir);
  const std::string ckpt = dir.file("c.ckpt");
  write_file_atomic(ckpt, std::string("TJCKPT01") + std::string(40, '\0'));
  const std::string before = read_file(ckpt);
  expect_clean_error("eval-recon --ckpt " + ckpt + " --data " + x + " --fs 10 --json " + ckpt,
                     "is the input");
  expect_clean_error("encode --ckpt " + ckpt + " --data " + x + " --out " + x, "is the input");
  expect_clean_error("eval-recon --ckpt " + ckpt + " --data " + x + " --fs 10 --json " + x,
                     "is the input");
  EXPECT_EQ(read_file(ckpt), before);
}

TEST(HostileTorchCliTest, FitCodecAndTokenPolicyMistakes) {
  ScratchDir dir;
  const std::string x = make_dataset(dir);
  const std::string before = read_file(x);
  const std::string out = dir.file("f.codec");
  expect_clean_error("fit-codec --codec fast --data " + x + " --out " + x, "is the input");
  expect_clean_error("fit-codec --codec nope --data " + x + " --out " + out,
                     "unknown codec 'nope'");
  expect_clean_error("fit-codec --codec fast --data " + dir.file("missing.hdf5") + " --out " + out,
                     "missing.hdf5");
  expect_clean_error("fit-codec --codec fast --set vocab --data " + x + " --out " + out,
                     "expected key=value");
  expect_clean_error("fit-codec --codec fast --set colour=3 --data " + x + " --out " + out,
                     "colour");
  EXPECT_FALSE(fs::exists(out));
  auto fitted = run_command(trajcat("fit-codec --codec dct --data " + x + " --out " + out));
  ASSERT_EQ(fitted.exit_code, 0) << fitted.output;
  expect_clean_error("train-policy --data " + x + " --repr fast --out " + dir.file("p.ckpt"),
                     "--repr fast needs --codec");
  expect_clean_error("train-policy --data " + x + " --repr fast --codec " + out +
                         " --temperature -1 --out " + dir.file("p.ckpt"),
                     "--temperature");
  EXPECT_EQ(read_file(x), before);
}

TEST(HostileTorchCliTest, ImpossibleSizesAreRefusedBeforeAnyWork) {
  ScratchDir dir;
  const std::string x = make_dataset(dir);
  const std::string out = dir.file("t.ckpt");
  expect_clean_error("train-tokenizer --data " + x + " --out " + out + " --window 1e9", "--window");
  expect_clean_error(
      "train-tokenizer --data " + x + " --out " + out + " --window 60 --batch 100000", "GB");
  expect_clean_error("train-tokenizer --data " + x + " --out " + out + " --chunk 0", "--chunk");
  expect_clean_error("train-tokenizer --data " + x + " --out " + out + " --threads -1",
                     "--threads");
  expect_clean_error("train-tokenizer --data " + x + " --out " + out + " --fs-mix 10,0",
                     "--fs-mix");
  expect_clean_error("train-tokenizer --data " + x + " --out " + dir.file("nodir/t.ckpt"),
                     "nodir/t.ckpt");
  expect_clean_error("eval-recon --ckpt " + out + " --data " + x + " --fs 10 --stride 0",
                     "--stride");
  EXPECT_FALSE(fs::exists(out));
  EXPECT_FALSE(fs::exists(dir.file("t.metrics.jsonl")));
}

TEST(HostileTorchCliTest, ServingMistakesAreOneLineErrors) {
  ScratchDir dir;
  const std::string ckpt = dir.file("c.ckpt");
  write_file_atomic(ckpt, std::string("TJCKPT01") + std::string(40, '\0'));
  expect_clean_error("serve --policy " + dir.file("missing.ckpt"), "missing.ckpt");
  expect_clean_error("serve --policy " + ckpt, "c.ckpt");  // corrupt: verified on load
  expect_clean_error("serve --policy " + ckpt + " --workers 0", "--workers");
  expect_clean_error("serve --policy " + ckpt + " --tls-cert x.pem", "--tls-key");
  expect_clean_error("serve --policy " + ckpt + " --token-file " + dir.file("none"), "none");
  expect_clean_error("eval --task lift --fs 10", "give --policy");
  expect_clean_error("eval --policy " + ckpt + " --server 127.0.0.1:1 --task lift --fs 10",
                     "give --policy");
  expect_clean_error("eval --server 127.0.0.1:1 --task lift --fs 10 --timeout 0.3",
                     "127.0.0.1:1 GetInfo: UNAVAILABLE");
  expect_clean_error("eval --server 127.0.0.1:1 --task lift --fs 10 --blend cubic", "cubic");
  expect_clean_error("eval --server 127.0.0.1:1 --task lift --fs 10 --refill 0", "--refill");
  expect_clean_error("eval --server 127.0.0.1:1 --task lift --fs 10 --trace " + ckpt,
                     "c.ckpt");  // an output that is another kind of file is kept
}

}  // namespace
}  // namespace trajcat

namespace trajcat {
namespace {

TEST(HostileTorchCliTest, SweepMergeMistakesAreOneLineErrors) {
  ScratchDir dir;
  fs::create_directories(dir.file("empty"));
  expect_clean_error(
      "experiment sweep-merge --sweeps " + dir.file("none") + " --out " + dir.file("m"), "none");
  expect_clean_error(
      "experiment sweep-merge --sweeps " + dir.file("empty") + " --out " + dir.file("m"),
      "empty/sweep.json");
  write_file_atomic(dir.file("empty/sweep.json"), "{\"options\": 3}");
  expect_clean_error(
      "experiment sweep-merge --sweeps " + dir.file("empty") + " --out " + dir.file("m"),
      "is not a freq-sweep report");
  expect_clean_error("experiment sweep-merge --sweeps " + dir.file("empty") + " --out " +
                         dir.file("empty/sweep.json"),
                     "--out");
  EXPECT_EQ(read_file(dir.file("empty/sweep.json")), "{\"options\": 3}");
}

TEST(HostileTorchCliTest, SweepTokenizerBalanceMistakesAreOneLineErrors) {
  ScratchDir dir;
  write_file_atomic(dir.file("cat.ckpt"), "a tokenizer trained elsewhere");
  expect_clean_error(
      "experiment freq-sweep --tasks lift --cat-balance tasks --out " + dir.file("s"),
      "--cat-balance");
  expect_clean_error("experiment freq-sweep --tasks lift --cat-balance files --cat-tokenizer " +
                         dir.file("cat.ckpt") + " --out " + dir.file("s"),
                     "not to --cat-tokenizer");
  EXPECT_FALSE(fs::exists(dir.file("s")));  // refused before anything is written
}

}  // namespace
}  // namespace trajcat
