#include "trajcat/core/output_guard.h"

#include <cctype>
#include <cstring>
#include <filesystem>
#include <fstream>

#include "trajcat/core/error.h"
#include "trajcat/core/message_text.h"

namespace fs = std::filesystem;

namespace trajcat {
namespace {

std::string shown(const std::string& path) { return printable(path, 100); }

}  // namespace

const char* to_string(FileKind kind) {
  switch (kind) {
    case FileKind::kHdf5:
      return "an HDF5 dataset";
    case FileKind::kCheckpoint:
      return "a trajcat checkpoint";
    case FileKind::kJson:
      return "a JSON file";
    case FileKind::kCsv:
      return "a CSV file";
    case FileKind::kText:
      return "a text file";
    case FileKind::kPng:
      return "a PNG image";
    case FileKind::kMp4:
      return "an MP4 video";
    case FileKind::kOther:
      return "a binary file";
  }
  return "a file";
}

FileKind sniff_file_kind(const std::string& path) {
  std::ifstream f(path, std::ios::binary);
  char head[16] = {};
  f.read(head, sizeof head);
  const size_t n = static_cast<size_t>(f.gcount());
  if (n >= 8 && std::memcmp(head, "\x89HDF\r\n\x1a\n", 8) == 0) return FileKind::kHdf5;
  if (n >= 8 && std::memcmp(head, "TJCKPT01", 8) == 0) return FileKind::kCheckpoint;
  if (n >= 8 && std::memcmp(head, "\x89PNG\r\n\x1a\n", 8) == 0) return FileKind::kPng;
  if (n >= 8 && std::memcmp(head + 4, "ftyp", 4) == 0) return FileKind::kMp4;
  size_t i = 0;
  while (i < n && (head[i] == ' ' || head[i] == '\n' || head[i] == '\r' || head[i] == '\t')) ++i;
  if (i < n && (head[i] == '{' || head[i] == '[')) return FileKind::kJson;
  for (size_t k = 0; k < n; ++k) {
    const auto c = static_cast<unsigned char>(head[k]);
    if (c == 0 || (c < 0x20 && c != '\n' && c != '\r' && c != '\t')) return FileKind::kOther;
  }
  std::string ext = fs::path(path).extension().string();
  for (char& c : ext) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return ext == ".csv" ? FileKind::kCsv : FileKind::kText;
}

bool same_path(const std::string& a, const std::string& b) {
  std::error_code ec;
  if (fs::exists(a, ec) && fs::exists(b, ec)) {
    bool same = fs::equivalent(a, b, ec);
    return !ec && same;
  }
  fs::path ca = fs::weakly_canonical(fs::absolute(a, ec), ec);
  fs::path cb = fs::weakly_canonical(fs::absolute(b, ec), ec);
  return ca == cb;
}

void check_output(const OutputPath& output, const std::vector<std::string>& inputs,
                  bool overwrite) {
  if (output.path.empty()) return;
  const std::string& out = output.path;
  for (const std::string& in : inputs) {
    if (in.empty()) continue;
    TRAJCAT_CHECK(!same_path(out, in),
                  "{} '{}' is the input '{}': refusing to overwrite an input (write to another "
                  "file)",
                  output.flag, shown(out), shown(in));
  }
  std::error_code ec;
  const fs::path parent = fs::path(out).parent_path();
  TRAJCAT_CHECK(parent.empty() || fs::is_directory(parent, ec),
                "cannot write {} '{}': directory '{}' does not exist", output.flag, shown(out),
                shown(parent.string()));
  TRAJCAT_CHECK(!fs::is_directory(out, ec), "cannot write {} '{}': it is a directory", output.flag,
                shown(out));
  if (!fs::exists(out, ec) || overwrite) return;
  TRAJCAT_CHECK(fs::is_regular_file(out, ec),
                "{} '{}' exists and is not a regular file; pass --overwrite to replace it",
                output.flag, shown(out));
  if (fs::file_size(out, ec) == 0) return;
  const FileKind existing = sniff_file_kind(out);
  TRAJCAT_CHECK(existing == output.kind,
                "{} '{}' already exists and is {}, not {} as this command writes; pass "
                "--overwrite to replace it",
                output.flag, shown(out), to_string(existing), to_string(output.kind));
}

void check_output_directory(const std::string& flag, const std::string& dir,
                            const std::vector<std::string>& inputs) {
  if (dir.empty()) return;
  std::error_code ec;
  TRAJCAT_CHECK(!fs::exists(dir, ec) || fs::is_directory(dir, ec),
                "{} '{}' is an existing file, expected a directory to write into", flag,
                shown(dir));
  for (const std::string& in : inputs) {
    if (in.empty()) continue;
    TRAJCAT_CHECK(!same_path(dir, in), "{} '{}' is the input '{}': write the outputs elsewhere",
                  flag, shown(dir), shown(in));
  }
}

}  // namespace trajcat
