#include "data/lerobot_meta.h"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>

#include <nlohmann/json.hpp>

#include "trajcat/core/error.h"
#include "trajcat/core/message_text.h"
#include "trajcat/data/parquet.h"

namespace fs = std::filesystem;
using nlohmann::json;

namespace trajcat::data::lerobot {
namespace {

std::string read_text(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) fail("'{}': cannot open (missing file?)", path);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

json parse_json(const std::string& text, const std::string& where) {
  try {
    return json::parse(text);
  } catch (const json::exception& e) {
    fail("{}: malformed JSON: {}", where, describe_json_error(e));
  }
}

int64_t get_int(const json& obj, const char* key, const std::string& where) {
  auto it = obj.find(key);
  if (it == obj.end()) fail("{}: missing field '{}'", where, key);
  if (!it->is_number_integer())
    fail("{}: field '{}' is {}, expected an integer", where, key, it->dump());
  return it->get<int64_t>();
}

std::vector<std::string> flatten_names(const json& names) {
  if (names.is_array() && names.size() == 1 && names[0].is_array()) return flatten_names(names[0]);
  if (names.is_object() && names.size() == 1) return flatten_names(names.begin().value());
  std::vector<std::string> out;
  if (!names.is_array()) return out;
  for (const json& n : names) {
    if (!n.is_string()) return {};
    out.push_back(n.get<std::string>());
  }
  return out;
}

Feature parse_feature(const std::string& key, const json& f, const std::string& where) {
  const std::string field = fmt::format("{}: features.{}", where, key);
  if (!f.is_object()) fail("{} is {}, expected an object", field, f.dump());
  Feature out;
  auto dtype = f.find("dtype");
  if (dtype == f.end() || !dtype->is_string()) fail("{}: missing string field 'dtype'", field);
  out.dtype = dtype->get<std::string>();
  auto shape = f.find("shape");
  if (shape != f.end()) {
    if (!shape->is_array()) fail("{}.shape is {}, expected a list of sizes", field, shape->dump());
    for (const json& s : *shape) {
      if (!s.is_number_integer() || s.get<int64_t>() < 0) {
        fail("{}.shape is {}, expected a list of sizes", field, shape->dump());
      }
      out.shape.push_back(s.get<int64_t>());
    }
  }
  auto names = f.find("names");
  if (names != f.end()) out.names = flatten_names(*names);
  return out;
}

std::vector<std::string> episode_files_v3(const std::string& dir) {
  std::vector<std::string> files;
  std::error_code ec;
  fs::path root = fs::path(dir) / "meta" / "episodes";
  for (const auto& chunk : fs::directory_iterator(root, ec)) {
    if (!chunk.is_directory() || chunk.path().filename().string().rfind("chunk-", 0) != 0) continue;
    for (const auto& file : fs::directory_iterator(chunk.path(), ec)) {
      std::string name = file.path().filename().string();
      if (name.rfind("file-", 0) == 0 && file.path().extension() == ".parquet") {
        files.push_back(file.path().string());
      }
    }
  }
  std::sort(files.begin(), files.end());
  if (files.empty()) fail("'{}': no episode metadata (meta/episodes/chunk-*/file-*.parquet)", dir);
  return files;
}

std::vector<EpisodeMeta> read_episodes_v2(const std::string& dir) {
  const std::string path = (fs::path(dir) / "meta" / "episodes.jsonl").string();
  std::istringstream lines(read_text(path));
  std::vector<EpisodeMeta> out;
  std::string line;
  for (int number = 1; std::getline(lines, line); ++number) {
    if (line.find_first_not_of(" \t\r") == std::string::npos) continue;
    const std::string where = fmt::format("'{}' line {}", path, number);
    json row = parse_json(line, where);
    if (!row.is_object()) fail("{}: expected a JSON object", where);
    EpisodeMeta e;
    e.index = get_int(row, "episode_index", where);
    e.length = get_int(row, "length", where);
    auto tasks = row.find("tasks");
    if (tasks != row.end() && tasks->is_array()) {
      for (const json& t : *tasks) {
        if (t.is_string()) e.tasks.push_back(t.get<std::string>());
      }
    }
    out.push_back(std::move(e));
  }
  return out;
}

/// v3: each video feature's columns videos/<key>/{chunk_index, file_index, from_timestamp,
/// to_timestamp}, per episode row.
std::map<std::string, std::vector<EpisodeMeta::VideoSpan>> video_spans(const ParquetFile& f,
                                                                       size_t rows) {
  std::map<std::string, std::vector<EpisodeMeta::VideoSpan>> spans;
  const std::string prefix = "videos/", suffix = "/from_timestamp";
  for (const ParquetColumn& c : f.columns()) {
    const std::string& name = c.name;
    if (name.rfind(prefix, 0) != 0 || name.size() <= prefix.size() + suffix.size() ||
        name.compare(name.size() - suffix.size(), suffix.size(), suffix) != 0) {
      continue;
    }
    const std::string key = name.substr(prefix.size(), name.size() - prefix.size() - suffix.size());
    const std::string base = prefix + key + "/";
    std::vector<double> from = f.read_double_column(base + "from_timestamp");
    std::vector<double> to = f.has_column(base + "to_timestamp")
                                 ? f.read_double_column(base + "to_timestamp")
                                 : std::vector<double>(rows, -1.0);
    std::vector<int64_t> chunk = f.has_column(base + "chunk_index")
                                     ? f.read_int64_column(base + "chunk_index")
                                     : std::vector<int64_t>(rows, 0);
    std::vector<int64_t> file = f.has_column(base + "file_index")
                                    ? f.read_int64_column(base + "file_index")
                                    : std::vector<int64_t>(rows, 0);
    std::vector<EpisodeMeta::VideoSpan>& out = spans[key];
    for (size_t i = 0; i < rows && i < from.size(); ++i) {
      out.push_back({chunk[i], file[i], from[i], to[i]});
    }
  }
  return spans;
}

std::vector<EpisodeMeta> read_episodes_v3(const std::string& dir) {
  std::vector<EpisodeMeta> out;
  for (const std::string& path : episode_files_v3(dir)) {
    ParquetFile f = ParquetFile::open(path);
    std::vector<int64_t> index = f.read_int64_column("episode_index");
    std::vector<int64_t> length = f.read_int64_column("length");
    std::vector<int64_t> chunk = f.read_int64_column("data/chunk_index");
    std::vector<int64_t> file = f.read_int64_column("data/file_index");
    std::vector<int64_t> from, to;
    if (f.has_column("dataset_from_index") && f.has_column("dataset_to_index")) {
      from = f.read_int64_column("dataset_from_index");
      to = f.read_int64_column("dataset_to_index");
    }
    std::vector<std::vector<std::string>> tasks;
    if (f.has_column("tasks")) tasks = f.read_string_list_column("tasks");
    const auto spans = video_spans(f, index.size());
    for (size_t i = 0; i < index.size(); ++i) {
      EpisodeMeta e;
      e.index = index[i];
      e.length = length[i];
      e.data_chunk = chunk[i];
      e.data_file = file[i];
      if (!from.empty()) {
        e.from_index = from[i];
        e.to_index = to[i];
      }
      if (!tasks.empty()) e.tasks = tasks[i];
      for (const auto& [key, per_episode] : spans) {
        if (i < per_episode.size()) e.videos[key] = per_episode[i];
      }
      out.push_back(std::move(e));
    }
  }
  return out;
}

}  // namespace

Info read_info(const std::string& dir) {
  Info info;
  info.path = (fs::path(dir) / "meta" / "info.json").string();
  const std::string where = fmt::format("'{}'", info.path);
  json j = parse_json(read_text(info.path), where);
  if (!j.is_object()) fail("{}: expected a JSON object at the top level", where);

  auto version = j.find("codebase_version");
  if (version == j.end() || !version->is_string()) {
    fail("{}: missing string field 'codebase_version'", where);
  }
  info.codebase_version = version->get<std::string>();
  const std::string& v = info.codebase_version;
  if (v.rfind("v2.", 0) == 0) {
    info.major_version = 2;
  } else if (v.rfind("v3.", 0) == 0) {
    info.major_version = 3;
  } else {
    fail("{}: codebase_version '{}' is not supported (expected v2.x or v3.x)", where, v);
  }

  auto fps = j.find("fps");
  if (fps == j.end() || !fps->is_number()) fail("{}: missing numeric field 'fps'", where);
  info.fps = fps->get<double>();
  if (!std::isfinite(info.fps) || info.fps <= 0) {
    fail("{}: fps is {}, expected a positive rate in Hz", where, fps->dump());
  }

  auto data_path = j.find("data_path");
  if (data_path != j.end()) {
    if (!data_path->is_string())
      fail("{}: data_path is {}, expected a string", where, data_path->dump());
    info.data_path = data_path->get<std::string>();
  } else {
    info.data_path = info.major_version == 2
                         ? "data/chunk-{episode_chunk:03d}/episode_{episode_index:06d}.parquet"
                         : "data/chunk-{chunk_index:03d}/file-{file_index:03d}.parquet";
  }
  auto video_path = j.find("video_path");
  if (video_path != j.end() && video_path->is_string()) {
    info.video_path = video_path->get<std::string>();
  } else {
    info.video_path =
        info.major_version == 2
            ? "videos/chunk-{episode_chunk:03d}/{video_key}/episode_{episode_index:06d}.mp4"
            : "videos/{video_key}/chunk-{chunk_index:03d}/file-{file_index:03d}.mp4";
  }
  if (j.contains("chunks_size")) {
    info.chunks_size = get_int(j, "chunks_size", where);
    if (info.chunks_size <= 0) fail("{}: chunks_size is {}, expected > 0", where, info.chunks_size);
  }
  auto robot = j.find("robot_type");
  if (robot != j.end() && robot->is_string()) info.robot_type = robot->get<std::string>();

  auto features = j.find("features");
  if (features == j.end() || !features->is_object()) fail("{}: missing object 'features'", where);
  for (auto it = features->begin(); it != features->end(); ++it) {
    info.features[it.key()] = parse_feature(it.key(), it.value(), where);
  }
  return info;
}

std::vector<EpisodeMeta> read_episodes(const std::string& dir, const Info& info) {
  std::vector<EpisodeMeta> episodes =
      info.major_version == 2 ? read_episodes_v2(dir) : read_episodes_v3(dir);
  std::sort(episodes.begin(), episodes.end(),
            [](const EpisodeMeta& a, const EpisodeMeta& b) { return a.index < b.index; });
  for (size_t i = 0; i < episodes.size(); ++i) {
    const EpisodeMeta& e = episodes[i];
    if (e.index < 0 || (i > 0 && e.index == episodes[i - 1].index)) {
      fail("'{}': episode metadata lists episode_index {} {}", dir, e.index,
           e.index < 0 ? "(negative)" : "twice");
    }
    if (e.length <= 0) fail("'{}': episode {} has length {}, expected > 0", dir, e.index, e.length);
  }
  return episodes;
}

std::map<int64_t, std::string> read_tasks(const std::string& dir, const Info& info) {
  std::map<int64_t, std::string> tasks;
  std::error_code ec;
  if (info.major_version == 2) {
    const std::string path = (fs::path(dir) / "meta" / "tasks.jsonl").string();
    if (!fs::exists(path, ec)) return tasks;
    std::istringstream lines(read_text(path));
    std::string line;
    for (int number = 1; std::getline(lines, line); ++number) {
      if (line.find_first_not_of(" \t\r") == std::string::npos) continue;
      const std::string where = fmt::format("'{}' line {}", path, number);
      json row = parse_json(line, where);
      auto task = row.is_object() ? row.find("task") : row.end();
      if (task == row.end() || !task->is_string()) fail("{}: missing string field 'task'", where);
      tasks[get_int(row, "task_index", where)] = task->get<std::string>();
    }
    return tasks;
  }
  const std::string path = (fs::path(dir) / "meta" / "tasks.parquet").string();
  if (!fs::exists(path, ec)) return tasks;
  ParquetFile f = ParquetFile::open(path);
  std::vector<int64_t> index = f.read_int64_column("task_index");
  // pandas writes the task strings as its index: a column "task" or "__index_level_0__".
  std::string text_column;
  for (const char* name : {"task", "__index_level_0__"}) {
    if (f.has_column(name)) {
      text_column = name;
      break;
    }
  }
  for (const ParquetColumn& c : f.columns()) {
    if (text_column.empty() && c.type == ParquetType::kByteArray && !c.is_list)
      text_column = c.name;
  }
  if (text_column.empty()) fail("'{}': no task string column (expected 'task')", path);
  std::vector<std::string> text = f.read_string_column(text_column);
  for (size_t i = 0; i < index.size(); ++i) tasks[index[i]] = text[i];
  return tasks;
}

std::string expand_path_template(const std::string& pattern,
                                 const std::map<std::string, int64_t>& vars,
                                 const std::string& where) {
  std::string out;
  size_t pos = 0;
  while (pos < pattern.size()) {
    size_t open = pattern.find('{', pos);
    if (open == std::string::npos) {
      out += pattern.substr(pos);
      break;
    }
    out += pattern.substr(pos, open - pos);
    size_t close = pattern.find('}', open);
    if (close == std::string::npos) fail("{}: unclosed '{{' in '{}'", where, pattern);
    std::string field = pattern.substr(open + 1, close - open - 1);
    std::string name = field.substr(0, field.find(':'));
    std::string spec = field.size() > name.size() ? field.substr(name.size() + 1) : "";
    auto var = vars.find(name);
    if (var == vars.end()) fail("{}: unknown placeholder '{{{}}}' in '{}'", where, name, pattern);
    int width = 0;
    if (!spec.empty()) {
      bool ok = spec.back() == 'd';
      std::string digits = spec.substr(0, spec.size() - 1);
      for (char c : digits) ok = ok && std::isdigit(static_cast<unsigned char>(c));
      if (!ok || digits.size() > 3) {
        fail("{}: unsupported format '{{{}}}' in '{}' (expected {{name}} or {{name:0Nd}})", where,
             field, pattern);
      }
      width = digits.empty() ? 0 : std::stoi(digits);
    }
    out += fmt::format("{:0{}d}", var->second, width);
    pos = close + 1;
  }
  return out;
}

}  // namespace trajcat::data::lerobot
