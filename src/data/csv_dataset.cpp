#include "trajcat/data/csv_dataset.h"

#include <algorithm>
#include <cctype>
#include <charconv>
#include <cmath>
#include <map>
#include <optional>
#include <string_view>

#include <fmt/ranges.h>

#include "trajcat/core/atomic_file.h"
#include "trajcat/core/error.h"
#include "trajcat/data/timestamps.h"

namespace trajcat::data {
namespace {

struct Row {
  int64_t line = 0;  ///< 1-based line number in the file
  std::vector<std::string> fields;
};

struct Table {
  std::string path;
  int64_t header_line = 0;
  std::vector<std::string> header;
  std::vector<Row> rows;

  /// "'<path>' line <L> column <C> ('<name>')" for a cell of `row`.
  std::string cell(const Row& row, size_t column) const {
    return fmt::format("'{}' line {} column {} ('{}')", path, row.line, column + 1, header[column]);
  }
};

std::string_view trim(std::string_view s) {
  size_t b = s.find_first_not_of(" \t");
  if (b == std::string_view::npos) return {};
  size_t e = s.find_last_not_of(" \t");
  return s.substr(b, e - b + 1);
}

/// Splits one line at commas; a field may be double-quoted ("" inside stands for one quote).
std::vector<std::string> split_fields(std::string_view line, const std::string& path,
                                      int64_t line_number) {
  std::vector<std::string> fields;
  size_t i = 0;
  while (true) {
    while (i < line.size() && (line[i] == ' ' || line[i] == '\t')) ++i;
    std::string field;
    if (i < line.size() && line[i] == '"') {
      size_t start = i++;
      while (true) {
        if (i >= line.size()) {
          fail("'{}' line {} column {}: quoted field opened at character {} is not closed", path,
               line_number, fields.size() + 1, start + 1);
        }
        if (line[i] == '"') {
          if (i + 1 < line.size() && line[i + 1] == '"') {
            field += '"';
            i += 2;
            continue;
          }
          ++i;
          break;
        }
        field += line[i++];
      }
      while (i < line.size() && (line[i] == ' ' || line[i] == '\t')) ++i;
      if (i < line.size() && line[i] != ',') {
        fail("'{}' line {} column {}: unexpected text after a quoted field", path, line_number,
             fields.size() + 1);
      }
    } else {
      size_t comma = line.find(',', i);
      size_t end = comma == std::string_view::npos ? line.size() : comma;
      field = std::string(trim(line.substr(i, end - i)));
      i = end;
    }
    fields.push_back(std::move(field));
    if (i >= line.size()) break;
    ++i;  // the comma
  }
  return fields;
}

Table parse_table(const std::string& path) {
  std::string text = read_file(path);
  if (text.compare(0, 3, "\xEF\xBB\xBF") == 0) text.erase(0, 3);  // UTF-8 byte-order mark
  Table table;
  table.path = path;
  std::string_view rest(text);
  int64_t line_number = 0;
  while (!rest.empty()) {
    size_t newline = rest.find('\n');
    std::string_view line = rest.substr(0, newline);
    rest = newline == std::string_view::npos ? std::string_view() : rest.substr(newline + 1);
    ++line_number;
    if (!line.empty() && line.back() == '\r') line.remove_suffix(1);
    if (trim(line).empty()) continue;
    std::vector<std::string> fields = split_fields(line, path, line_number);
    if (table.header.empty()) {
      table.header = std::move(fields);
      table.header_line = line_number;
      continue;
    }
    TRAJCAT_CHECK(fields.size() == table.header.size(),
                  "'{}' line {}: {} fields, but the header (line {}) has {} columns", path,
                  line_number, fields.size(), table.header_line, table.header.size());
    table.rows.push_back(Row{line_number, std::move(fields)});
  }
  TRAJCAT_CHECK(!table.header.empty(), "'{}': empty file, expected a header row and data rows",
                path);
  TRAJCAT_CHECK(!table.rows.empty(), "'{}': only a header row, no data rows", path);
  for (size_t c = 0; c < table.header.size(); ++c) {
    TRAJCAT_CHECK(!table.header[c].empty(), "'{}' line {} column {}: empty column name", path,
                  table.header_line, c + 1);
    for (size_t b = 0; b < c; ++b) {
      TRAJCAT_CHECK(table.header[b] != table.header[c],
                    "'{}' line {} column {}: duplicate column name '{}' (also column {})", path,
                    table.header_line, c + 1, table.header[c], b + 1);
    }
  }
  return table;
}

template <typename T>
std::optional<T> parse_number(std::string_view text) {
  if (!text.empty() && text.front() == '+') text.remove_prefix(1);
  T value{};
  auto [end, ec] = std::from_chars(text.data(), text.data() + text.size(), value);
  if (text.empty() || ec != std::errc() || end != text.data() + text.size()) return std::nullopt;
  return value;
}

template <typename T>
T number_at(const Table& table, const Row& row, size_t column) {
  const std::string& text = row.fields[column];
  TRAJCAT_CHECK(!text.empty(), "{}: empty cell, expected a number", table.cell(row, column));
  std::optional<T> value = parse_number<T>(text);
  TRAJCAT_CHECK(value.has_value(), "{}: '{}' is not a number", table.cell(row, column), text);
  return *value;
}

/// "name_12" → ("name", 12).
std::optional<std::pair<std::string, int64_t>> split_index(const std::string& name) {
  size_t underscore = name.rfind('_');
  if (underscore == std::string::npos || underscore == 0 || underscore + 1 == name.size() ||
      name.size() - underscore > 10) {
    return std::nullopt;
  }
  for (size_t i = underscore + 1; i < name.size(); ++i) {
    if (!std::isdigit(static_cast<unsigned char>(name[i]))) return std::nullopt;
  }
  return std::make_pair(name.substr(0, underscore), std::stoll(name.substr(underscore + 1)));
}

/// Columns of one multi-column field (the actions or one observation stream): either indexed
/// (`<base>_0..<base>_{k-1}`, any header order) or named (`<base>.<name>`, header order).
struct FieldColumns {
  std::map<int64_t, size_t> indexed;
  std::vector<size_t> named;
  std::vector<std::string> names;

  bool empty() const { return indexed.empty() && named.empty(); }

  std::vector<size_t> ordered(const Table& table, const std::string& base) const {
    TRAJCAT_CHECK(indexed.empty() || named.empty(),
                  "'{}': columns mix {}_<i> and {}.<name> forms; use one", table.path, base, base);
    if (!named.empty()) return named;
    std::vector<size_t> out;
    int64_t expected = 0;
    for (const auto& [index, column] : indexed) {
      TRAJCAT_CHECK(index == expected, "'{}': column {}_{} is missing (found {}_{} at column {})",
                    table.path, base, expected, base, index, column + 1);
      out.push_back(column);
      ++expected;
    }
    return out;
  }
};

struct Layout {
  std::optional<size_t> episode, time, task;
  std::vector<size_t> actions;
  std::vector<std::string> action_names;
  std::map<std::string, std::vector<size_t>> observations;
  std::vector<std::string> ignored;  ///< non-numeric columns left out
};

/// Files `name` (minus `prefix`) under `columns` as indexed, named or whole-field.
bool add_field_column(FieldColumns& columns, const std::string& base, const std::string& rest,
                      size_t column) {
  if (rest.empty()) {
    columns.named.push_back(column);
    columns.names.push_back(base);
    return true;
  }
  if (rest[0] == '.' && rest.size() > 1) {
    columns.named.push_back(column);
    columns.names.push_back(rest.substr(1));
    return true;
  }
  if (rest[0] == '_') {
    auto split = split_index(base + rest);
    if (split && split->first == base) {
      columns.indexed.emplace(split->second, column);
      return true;
    }
  }
  return false;
}

Layout classify(const Table& table, const LoadOptions& options) {
  Layout layout;
  const std::string action_base = options.action_key.empty() ? "action" : options.action_key;
  FieldColumns actions;
  std::map<std::string, FieldColumns> observations;
  std::vector<size_t> others;
  auto is_action = [&](const std::string& name, size_t c) {
    return name.compare(0, action_base.size(), action_base) == 0 &&
           add_field_column(actions, action_base, name.substr(action_base.size()), c);
  };
  for (size_t c = 0; c < table.header.size(); ++c) {
    const std::string& name = table.header[c];
    if ((name == "episode" || name == "episode_index") && !layout.episode) {
      layout.episode = c;
    } else if ((name == "time" || name == "timestamp") && !layout.time) {
      layout.time = c;
    } else if (name == "task") {
      layout.task = c;
    } else if (is_action(name, c)) {
      continue;
    } else if (name.compare(0, 4, "obs.") == 0 && name.size() > 4) {
      std::string rest = name.substr(4);
      size_t dot = rest.find('.');
      auto split = split_index(rest);
      std::string stream = dot != std::string::npos ? rest.substr(0, dot)
                           : split                  ? split->first
                                                    : rest;
      add_field_column(observations[stream], stream, rest.substr(stream.size()), c);
    } else {
      others.push_back(c);
    }
  }
  if (!actions.empty()) {
    layout.actions = actions.ordered(table, action_base);
    if (!actions.names.empty()) layout.action_names = actions.names;
  } else {
    TRAJCAT_CHECK(options.action_key.empty(),
                  "'{}': no action column '{}', '{}_<i>' or '{}.<name>' in the header", table.path,
                  action_base, action_base, action_base);
    const Row& first = table.rows.front();
    for (size_t c : others) {
      if (parse_number<float>(first.fields[c])) {
        layout.actions.push_back(c);
        layout.action_names.push_back(table.header[c]);
      } else {
        layout.ignored.push_back(table.header[c]);
      }
    }
    TRAJCAT_CHECK(!layout.actions.empty(),
                  "'{}': no action columns (expected action_0.., action.<name>, or numeric "
                  "columns besides episode/time/obs.*)",
                  table.path);
  }
  for (const auto& [stream, columns] : observations) {
    layout.observations[stream] = columns.ordered(table, "obs." + stream);
  }
  return layout;
}

/// Row indices of each episode, in file order; rows of one episode must be contiguous.
std::vector<std::vector<size_t>> split_episodes(const Table& table, const Layout& layout,
                                                std::vector<std::string>& keys) {
  std::vector<std::vector<size_t>> episodes;
  if (!layout.episode) {
    episodes.emplace_back(table.rows.size());
    for (size_t r = 0; r < table.rows.size(); ++r) episodes[0][r] = r;
    keys.emplace_back();
    return episodes;
  }
  const size_t c = *layout.episode;
  for (size_t r = 0; r < table.rows.size(); ++r) {
    const std::string& key = table.rows[r].fields[c];
    TRAJCAT_CHECK(!key.empty(), "{}: empty episode value", table.cell(table.rows[r], c));
    if (keys.empty() || keys.back() != key) {
      TRAJCAT_CHECK(std::find(keys.begin(), keys.end(), key) == keys.end(),
                    "{}: episode '{}' resumes after other episodes' rows (an episode's rows must "
                    "be contiguous)",
                    table.cell(table.rows[r], c), key);
      keys.push_back(key);
      episodes.emplace_back();
    }
    episodes.back().push_back(r);
  }
  return episodes;
}

/// What the time column says about one episode.
struct EpisodeTime {
  std::optional<double> fs;        ///< 1 / median step when regular, else the nominal rate
  std::vector<double> timestamps;  ///< the column's seconds when irregular, else empty
};

/// The times of one episode's rows: they must be finite and increase. Regular steps (all within
/// 1% of the median) give fs = 1 / median and no timestamps; irregular ones keep the timestamps
/// and give the nominal rate (data/timestamps.h). A single row gives nothing.
EpisodeTime time_of_episode(const Table& table, const std::vector<size_t>& rows, size_t column) {
  EpisodeTime out;
  if (rows.size() < 2) return out;
  std::vector<double> times;
  times.reserve(rows.size());
  for (size_t i = 0; i < rows.size(); ++i) {
    const Row& row = table.rows[rows[i]];
    double t = number_at<double>(table, row, column);
    TRAJCAT_CHECK(std::isfinite(t), "{}: time {} is not a finite number of seconds",
                  table.cell(row, column), row.fields[column]);
    TRAJCAT_CHECK(times.empty() || t > times.back(),
                  "{}: time {} does not increase (previous row {})", table.cell(row, column), t,
                  times.back());
    times.push_back(t);
  }
  out.fs = rate_from_timestamps(times);
  if (!is_regular(times, 1.0 / step_stats(times).median)) out.timestamps = std::move(times);
  return out;
}

/// The rate of every episode: from the time column, else LoadOptions::fs. Irregular episodes
/// also get their timestamps (`timestamps[e]`, empty when regular).
std::vector<double> episode_rates(const Table& table, const Layout& layout,
                                  const std::vector<std::vector<size_t>>& episodes,
                                  const LoadOptions& options,
                                  std::vector<std::vector<double>>& timestamps) {
  std::vector<std::optional<double>> from_time(episodes.size());
  timestamps.assign(episodes.size(), {});
  std::vector<double> known;
  if (layout.time) {
    for (size_t e = 0; e < episodes.size(); ++e) {
      EpisodeTime time = time_of_episode(table, episodes[e], *layout.time);
      from_time[e] = time.fs;
      timestamps[e] = std::move(time.timestamps);
      if (from_time[e]) known.push_back(*from_time[e]);
    }
  }
  std::optional<double> fallback;
  if (!known.empty()) {  // single-row episodes take the median rate of the others
    std::nth_element(known.begin(), known.begin() + known.size() / 2, known.end());
    fallback = known[known.size() / 2];
  }
  std::vector<double> rates(episodes.size());
  for (size_t e = 0; e < episodes.size(); ++e) {
    std::optional<double> recorded = from_time[e] ? from_time[e] : fallback;
    if (recorded) {
      // A jittered log's nominal rate may be given within 10% of its mean rate (a "1 kHz" log
      // with stalls averages below 1 kHz); a regular one's must match its step within 1%.
      const double tolerance = timestamps[e].empty() ? 0.01 : 0.1;
      TRAJCAT_CHECK(options.fs == 0.0 || std::abs(options.fs - *recorded) <= tolerance * *recorded,
                    "'{}' episode {}: the time column gives {} Hz{} but {} Hz was given ({})",
                    table.path, e, *recorded,
                    timestamps[e].empty() ? "" : " on average (irregular steps)", options.fs,
                    options.rate_flag);
      rates[e] = options.fs > 0 ? options.fs : *recorded;
    } else if (options.fs > 0) {
      rates[e] = options.fs;
    } else {
      TRAJCAT_CHECK(!options.require_rate,
                    "'{}' records no rate (no time/timestamp column with two or more rows per "
                    "episode): pass the rate with {} <Hz>",
                    table.path, options.rate_flag);
      rates[e] = 0.0;
    }
  }
  return rates;
}

Array2f read_columns(const Table& table, const std::vector<size_t>& rows,
                     const std::vector<size_t>& columns) {
  Array2f m(static_cast<int64_t>(rows.size()), static_cast<int64_t>(columns.size()));
  for (size_t r = 0; r < rows.size(); ++r) {
    const Row& row = table.rows[rows[r]];
    float* out = m.row(static_cast<int64_t>(r));
    for (size_t c = 0; c < columns.size(); ++c) out[c] = number_at<float>(table, row, columns[c]);
  }
  return m;
}

}  // namespace

Dataset read_csv(const std::string& path, const LoadOptions& options) {
  Table table = parse_table(path);
  Layout layout = classify(table, options);
  std::vector<std::string> keys;
  std::vector<std::vector<size_t>> episodes = split_episodes(table, layout, keys);
  options.episodes.check_within(static_cast<int64_t>(episodes.size()), path);
  std::vector<std::vector<double>> timestamps;
  std::vector<double> rates = episode_rates(table, layout, episodes, options, timestamps);

  Dataset dataset;
  dataset.source = path;
  dataset.format = "csv";
  for (size_t e = 0; e < episodes.size(); ++e) {
    if (!options.episodes.contains(static_cast<int64_t>(e))) continue;
    const std::vector<size_t>& rows = episodes[e];
    Episode episode;
    episode.source = path;
    episode.index = static_cast<int64_t>(e);
    episode.fs = rates[e];
    episode.timestamps = std::move(timestamps[e]);
    episode.actions = read_columns(table, rows, layout.actions);
    episode.action_names = layout.action_names;
    if (options.load_observations) {
      for (const auto& [stream, columns] : layout.observations) {
        episode.observations[stream] = read_columns(table, rows, columns);
      }
    }
    if (layout.task) episode.task = table.rows[rows.front()].fields[*layout.task];
    if (layout.episode) episode.metadata["episode"] = keys[e];
    if (!layout.ignored.empty()) {
      episode.metadata["ignored_columns"] = fmt::format("{}", fmt::join(layout.ignored, ", "));
    }
    dataset.episodes.push_back(std::move(episode));
  }
  return dataset;
}

}  // namespace trajcat::data
