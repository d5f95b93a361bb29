#include "trajcat/core/file_digest.h"

#include <gtest/gtest.h>

#include "support/test_support.h"
#include "trajcat/core/atomic_file.h"
#include "trajcat/core/checkpoint_file.h"
#include "trajcat/core/error.h"

namespace trajcat {
namespace {

TEST(FileDigest, Sha256OfKnownVectors) {
  EXPECT_EQ(sha256_hex(""), "e3b0c44298fc1c149afbf4c8996fb92427ae41e4649b934ca495991b7852b855");
  EXPECT_EQ(sha256_hex("abc"), "ba7816bf8f01cfea414140de5dae2223b00361a396177a9cb410ff61f20015ad");
  testing::ScratchDir dir;
  const std::string path = dir.file("abc.txt");
  write_file_atomic(path, "abc");
  EXPECT_EQ(file_sha256(path), sha256_hex("abc"));
  // Larger than one read buffer.
  const std::string big(200000, 'x');
  write_file_atomic(path, big);
  EXPECT_EQ(file_sha256(path), sha256_hex(big));
}

TEST(FileDigest, TellsCheckpointsApartWhereTheirCrc32CannotAndNamesUnreadableFiles) {
  testing::ScratchDir dir;
  const std::string a = dir.file("a.ckpt"), b = dir.file("b.ckpt");
  CheckpointWriter wa, wb;
  wa.put_json("config", {{"K", 4}});
  wb.put_json("config", {{"K", 8}});
  wa.write(a);
  wb.write(b);
  // Each file ends with the CRC-32 of what precedes it and the same end magic, so the CRC-32
  // of the whole file is one constant: the reason the sweep fingerprints with SHA-256.
  EXPECT_EQ(crc32_of(read_file(a)), crc32_of(read_file(b)));
  EXPECT_NE(file_sha256(a), file_sha256(b));
  const std::string e = testing::error_of([&] { file_sha256(dir.file("missing.ckpt")); });
  EXPECT_NE(e.find("missing.ckpt"), std::string::npos) << e;
}

}  // namespace
}  // namespace trajcat
