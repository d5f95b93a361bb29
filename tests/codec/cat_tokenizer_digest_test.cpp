// The tokenizer fingerprint freq-sweep records: the same tokenizer in other bytes (another
// training record or optimizer state) hashes alike, other weights, config or normalizer do not.

#include "trajcat/codec/cat_tokenizer_digest.h"

#include <gtest/gtest.h>

#include <string>

#include <nlohmann/json.hpp>

#include "support/test_support.h"
#include "trajcat/core/atomic_file.h"
#include "trajcat/core/checkpoint_file.h"
#include "trajcat/core/file_digest.h"

namespace trajcat::codec {
namespace {

/// A checkpoint with the tokenizer sections given and a training record and optimizer state.
void write_tokenizer(const std::string& path, const nlohmann::json& config,
                     const std::string& model, const std::string& optimizer,
                     const nlohmann::json& training) {
  CheckpointWriter w;
  w.put_json("config", config);
  w.put_json("format", {{"kind", "trajcat.cat"}, {"version", 1}});
  w.put_json("normalizer", {{"mode", "quantile"}, {"scale", {1.0, 2.0}}});
  w.put_json("training", training);
  w.put_blob("model", model);
  w.put_blob("optimizer", optimizer);
  w.write(path);
}

TEST(CatTokenizerDigest, SameTokenizerInOtherBytesHashesAlike) {
  testing::ScratchDir dir;
  const nlohmann::json config = {{"num_latents", 4}};
  const std::string a = dir.file("a.ckpt"), b = dir.file("b.ckpt");
  write_tokenizer(a, config, "weights", "adamw state, one order", {{"out", "a.ckpt"}});
  write_tokenizer(b, config, "weights", "state adamw, another order", {{"out", "b.ckpt"}});
  EXPECT_NE(file_sha256(a), file_sha256(b));
  EXPECT_EQ(cat_tokenizer_digest(a), cat_tokenizer_digest(b));
  EXPECT_EQ(cat_tokenizer_digest(a).size(), 64u);
}

TEST(CatTokenizerDigest, OtherWeightsOrConfigHashApart) {
  testing::ScratchDir dir;
  const std::string a = dir.file("a.ckpt"), b = dir.file("b.ckpt"), c = dir.file("c.ckpt");
  write_tokenizer(a, {{"num_latents", 4}}, "weights", "", {});
  write_tokenizer(b, {{"num_latents", 4}}, "weightz", "", {});
  write_tokenizer(c, {{"num_latents", 8}}, "weights", "", {});
  EXPECT_NE(cat_tokenizer_digest(a), cat_tokenizer_digest(b));
  EXPECT_NE(cat_tokenizer_digest(a), cat_tokenizer_digest(c));
}

TEST(CatTokenizerDigest, NamesFilesThatAreNoTokenizer) {
  testing::ScratchDir dir;
  const std::string text = dir.file("text.ckpt"), bare = dir.file("bare.ckpt");
  write_file_atomic(text, "not a checkpoint");
  EXPECT_NE(testing::error_of([&] { cat_tokenizer_digest(text); }).find("text.ckpt"),
            std::string::npos);
  CheckpointWriter w;
  w.put_json("config", {{"num_latents", 4}});
  w.write(bare);
  const std::string e = testing::error_of([&] { cat_tokenizer_digest(bare); });
  EXPECT_NE(e.find("bare.ckpt"), std::string::npos) << e;
  EXPECT_NE(e.find("'model'"), std::string::npos) << e;
  EXPECT_NE(testing::error_of([&] {
              cat_tokenizer_digest(dir.file("missing.ckpt"));
            }).find("missing.ckpt"),
            std::string::npos);
}

}  // namespace
}  // namespace trajcat::codec
