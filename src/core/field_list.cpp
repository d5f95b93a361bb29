#include "trajcat/core/field_list.h"

#include <algorithm>

namespace trajcat::fields::detail {

std::string join(const std::vector<std::string>& names) {
  std::string out;
  for (const auto& n : names) out += (out.empty() ? "" : ", ") + n;
  return out.empty() ? "none" : out;
}

void wrong_type(const std::string& what, const std::string& field, const char* expected,
                const nlohmann::json& got) {
  fail("{}: field '{}' must be {}, got {}", what, field, expected, printable(got.dump()));
}

bool read_bool(const nlohmann::json& v, const std::string& what, const std::string& field) {
  if (v.is_boolean()) return v.get<bool>();
  if (v.is_string() && v.get<std::string>() == "on") return true;
  if (v.is_string() && v.get<std::string>() == "off") return false;
  wrong_type(what, field, "true/false or \"on\"/\"off\"", v);
}

namespace {

/// A JSON number that is a whole number within ±2^53 (exact as a double).
bool integral_float(const nlohmann::json& v) {
  if (!v.is_number_float()) return false;
  const double d = v.get<double>();
  return std::isfinite(d) && std::floor(d) == d && std::fabs(d) <= 9007199254740992.0;
}

}  // namespace

int64_t read_int(const nlohmann::json& v, const std::string& what, const std::string& field,
                 int64_t low, int64_t high) {
  int64_t out = 0;
  if (v.is_number_unsigned()) {
    const uint64_t u = v.get<uint64_t>();
    TRAJCAT_CHECK(u <= static_cast<uint64_t>(high), "{}: field '{}' must be at most {}, got {}",
                  what, field, high, u);
    out = static_cast<int64_t>(u);
  } else if (v.is_number_integer()) {
    out = v.get<int64_t>();
  } else if (integral_float(v)) {
    out = static_cast<int64_t>(v.get<double>());
  } else {
    wrong_type(what, field, "an integer", v);
  }
  TRAJCAT_CHECK(out >= low && out <= high, "{}: field '{}' must be in [{}, {}], got {}", what,
                field, low, high, out);
  return out;
}

uint64_t read_uint(const nlohmann::json& v, const std::string& what, const std::string& field) {
  if (v.is_number_unsigned()) return v.get<uint64_t>();
  if (v.is_number_integer() || integral_float(v)) {
    const int64_t i = read_int(v, what, field, 0, std::numeric_limits<int64_t>::max());
    return static_cast<uint64_t>(i);
  }
  wrong_type(what, field, "a non-negative integer", v);
}

namespace {

/// Edit distance between two short names (insertions, deletions, substitutions).
size_t edit_distance(const std::string& a, const std::string& b) {
  std::vector<size_t> row(b.size() + 1);
  for (size_t j = 0; j <= b.size(); ++j) row[j] = j;
  for (size_t i = 1; i <= a.size(); ++i) {
    size_t diagonal = row[0];
    row[0] = i;
    for (size_t j = 1; j <= b.size(); ++j) {
      const size_t above = row[j];
      row[j] = std::min({row[j] + 1, row[j - 1] + 1, diagonal + (a[i - 1] != b[j - 1] ? 1 : 0)});
      diagonal = above;
    }
  }
  return row[b.size()];
}

/// "did you mean 'x'? " for the closest name within a third of the key's length, else "".
std::string suggestion(const std::string& key, const std::vector<std::string>& names) {
  if (key.size() > 64) return "";
  const std::string* best = nullptr;
  size_t best_distance = std::max<size_t>(2, key.size() / 3) + 1;
  for (const auto& n : names) {
    const size_t d = edit_distance(key, n);
    if (d < best_distance) {
      best = &n;
      best_distance = d;
    }
  }
  return best ? "did you mean '" + *best + "'? " : "";
}

}  // namespace

void Reader::check_unknown() const {
  for (const auto& item : in_.items()) {
    if (std::find(seen_.begin(), seen_.end(), item.key()) != seen_.end()) continue;
    fail("{}: unknown field '{}{}' ({}valid: {})", what_, prefix_, printable(item.key()),
         suggestion(item.key(), seen_), join(seen_));
  }
}

}  // namespace trajcat::fields::detail
