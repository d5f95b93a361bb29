#include "trajcat/core/atomic_file.h"

#include <gtest/gtest.h>

#include <filesystem>

#include "support/test_support.h"
#include "trajcat/core/error.h"

namespace trajcat {
namespace {

namespace fs = std::filesystem;

TEST(AtomicFileTest, WritesAndReadsBack) {
  testing::ScratchDir dir;
  write_file_atomic(dir.file("a.bin"), std::string("hello\0world", 11));
  EXPECT_EQ(read_file(dir.file("a.bin")), std::string("hello\0world", 11));
}

TEST(AtomicFileTest, UncommittedLeavesNothingAndKeepsOldTarget) {
  testing::ScratchDir dir;
  write_file_atomic(dir.file("keep.txt"), "old");
  try {
    AtomicFile out(dir.file("keep.txt"));
    write_file_atomic(out.temp_path(), "partial");
    throw Error("simulated failure mid-write");
  } catch (const Error&) {
  }
  EXPECT_EQ(read_file(dir.file("keep.txt")), "old");
  int entries = 0;
  for (const auto& e : fs::directory_iterator(dir.path())) {
    (void)e;
    ++entries;
  }
  EXPECT_EQ(entries, 1) << "a temporary file was left behind";
}

TEST(AtomicFileTest, MissingDirectoryIsAClearError) {
  testing::ScratchDir dir;
  try {
    write_file_atomic(dir.file("no/such/dir/x.txt"), "x");
    FAIL() << "expected an error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("does not exist"), std::string::npos) << e.what();
  }
}

TEST(AtomicFileTest, ReadMissingFileNamesIt) {
  try {
    read_file("/nonexistent/trajcat-file");
    FAIL();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("/nonexistent/trajcat-file"), std::string::npos);
  }
}

}  // namespace
}  // namespace trajcat
