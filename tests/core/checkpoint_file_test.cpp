#include "trajcat/core/checkpoint_file.h"

#include <gtest/gtest.h>

#include <random>

#include "support/test_support.h"
#include "trajcat/core/atomic_file.h"
#include "trajcat/core/error.h"

namespace trajcat {
namespace {

CheckpointWriter sample_writer() {
  CheckpointWriter w;
  w.put_json("config", {{"K", 4}, {"preset", "small"}});
  std::string blob;
  for (int i = 0; i < 5000; ++i) blob.push_back(static_cast<char>(i * 31 % 251));
  w.put_blob("model", blob);
  w.put_blob("empty", "");
  return w;
}

TEST(CheckpointFileTest, RoundTrip) {
  testing::ScratchDir dir;
  sample_writer().write(dir.file("a.ckpt"));
  auto r = CheckpointReader::open(dir.file("a.ckpt"));
  EXPECT_EQ(r.json("config")["K"], 4);
  EXPECT_EQ(r.blob("model").size(), 5000u);
  EXPECT_EQ(r.blob("model")[7], static_cast<char>(7 * 31 % 251));
  EXPECT_TRUE(r.blob("empty").empty());
  EXPECT_TRUE(r.has("config"));
  EXPECT_FALSE(r.has("optimizer"));
  EXPECT_THROW(r.blob("optimizer"), Error);
  EXPECT_THROW(r.json("model"), Error);
}

TEST(CheckpointFileTest, EveryTruncationIsRejected) {
  std::string bytes = sample_writer().serialize();
  for (size_t cut = 0; cut < bytes.size(); cut += 97) {
    EXPECT_THROW(CheckpointReader::from_bytes(bytes.substr(0, cut), "cut"), Error) << cut;
  }
}

TEST(CheckpointFileTest, EveryByteFlipIsRejected) {
  std::string bytes = sample_writer().serialize();
  std::mt19937 rng(7);
  for (int i = 0; i < 400; ++i) {
    std::string bad = bytes;
    size_t at = rng() % bad.size();
    bad[at] = static_cast<char>(bad[at] ^ (1 + rng() % 255));
    EXPECT_THROW(CheckpointReader::from_bytes(bad, "flip"), Error) << "flip at " << at;
  }
}

TEST(CheckpointFileTest, ForeignFileNamesThePath) {
  testing::ScratchDir dir;
  write_file_atomic(dir.file("x.ckpt"), "this is not a checkpoint at all, just text");
  try {
    CheckpointReader::open(dir.file("x.ckpt"));
    FAIL();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("x.ckpt"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("not a trajcat checkpoint"), std::string::npos);
  }
}

}  // namespace
}  // namespace trajcat
