#include "trajcat/core/output_guard.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>

#include "support/test_support.h"
#include "trajcat/core/error.h"

namespace trajcat {
namespace {

namespace fs = std::filesystem;

void write(const std::string& path, const std::string& bytes) {
  std::ofstream(path, std::ios::binary) << bytes;
}

std::string error_of(const OutputPath& out, const std::vector<std::string>& inputs,
                     bool overwrite = false) {
  try {
    check_output(out, inputs, overwrite);
  } catch (const Error& e) {
    return e.what();
  }
  return "";
}

TEST(OutputGuardTest, RefusesAnInputUnderEveryName) {
  testing::ScratchDir dir;
  const std::string x = dir.file("x.hdf5");
  write(x, "\x89HDF\r\n\x1a\n rest");
  fs::create_symlink(x, dir.file("link.hdf5"));
  fs::create_hard_link(x, dir.file("hard.hdf5"));
  fs::create_directory(dir.file("sub"));
  const std::string dotted = dir.path() + "/sub/../x.hdf5";
  for (const std::string& out : {x, dir.file("link.hdf5"), dir.file("hard.hdf5"), dotted}) {
    std::string e = error_of({"output", out, FileKind::kHdf5}, {x});
    EXPECT_NE(e.find("is the input"), std::string::npos) << out << ": " << e;
    EXPECT_NE(e.find("output"), std::string::npos) << e;
    // --overwrite never makes an input writable.
    EXPECT_FALSE(error_of({"output", out, FileKind::kHdf5}, {x}, true).empty()) << out;
  }
  // "./x" relative to the working directory.
  const fs::path cwd = fs::current_path();
  fs::current_path(dir.path());
  EXPECT_FALSE(error_of({"output", "./x.hdf5", FileKind::kHdf5}, {"x.hdf5"}).empty());
  EXPECT_TRUE(error_of({"output", "./y.hdf5", FileKind::kHdf5}, {"x.hdf5"}).empty());
  fs::current_path(cwd);
}

TEST(OutputGuardTest, RefusesAnotherKindOfFileUnlessOverwrite) {
  testing::ScratchDir dir;
  write(dir.file("c.ckpt"), std::string("TJCKPT01") + std::string(32, '\0'));
  write(dir.file("d.hdf5"), "\x89HDF\r\n\x1a\n rest");
  write(dir.file("r.json"), "  {\"a\": 1}");
  write(dir.file("a.csv"), "t,a\n0,1\n");
  EXPECT_EQ(sniff_file_kind(dir.file("c.ckpt")), FileKind::kCheckpoint);
  EXPECT_EQ(sniff_file_kind(dir.file("d.hdf5")), FileKind::kHdf5);
  EXPECT_EQ(sniff_file_kind(dir.file("r.json")), FileKind::kJson);
  EXPECT_EQ(sniff_file_kind(dir.file("a.csv")), FileKind::kCsv);

  std::string e = error_of({"--json", dir.file("c.ckpt"), FileKind::kJson}, {});
  EXPECT_NE(e.find("a trajcat checkpoint"), std::string::npos) << e;
  EXPECT_NE(e.find("--overwrite"), std::string::npos) << e;
  EXPECT_TRUE(error_of({"--json", dir.file("c.ckpt"), FileKind::kJson}, {}, true).empty());
  EXPECT_FALSE(error_of({"--out", dir.file("d.hdf5"), FileKind::kCheckpoint}, {}).empty());
  EXPECT_FALSE(error_of({"--json", dir.file("a.csv"), FileKind::kJson}, {}).empty());
  // The same kind is replaced (a rerun), and a new file is fine.
  EXPECT_TRUE(error_of({"--json", dir.file("r.json"), FileKind::kJson}, {}).empty());
  EXPECT_TRUE(error_of({"--out", dir.file("new.ckpt"), FileKind::kCheckpoint}, {}).empty());
}

TEST(OutputGuardTest, RefusesMissingDirectoriesAndDirectories) {
  testing::ScratchDir dir;
  std::string e = error_of({"--out", dir.file("nodir/t.ckpt"), FileKind::kCheckpoint}, {});
  EXPECT_NE(e.find("does not exist"), std::string::npos) << e;
  EXPECT_NE(e.find("t.ckpt"), std::string::npos) << e;
  e = error_of({"--out", dir.path(), FileKind::kCheckpoint}, {});
  EXPECT_NE(e.find("is a directory"), std::string::npos) << e;
  write(dir.file("f"), "x");
  EXPECT_THROW(check_output_directory("--out", dir.file("f"), {}), Error);
  EXPECT_THROW(check_output_directory("--out", dir.path(), {dir.path() + "/."}), Error);
  EXPECT_NO_THROW(check_output_directory("--out", dir.file("results"), {dir.file("f")}));
}

}  // namespace
}  // namespace trajcat
