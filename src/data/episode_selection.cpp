#include "trajcat/data/episode_selection.h"

#include <cctype>

#include "trajcat/core/error.h"

namespace trajcat::data {
namespace {

int64_t parse_index(const std::string& text, const std::string& whole) {
  TRAJCAT_CHECK(!text.empty(), "episode selection '{}': empty index", whole);
  for (char c : text) {
    TRAJCAT_CHECK(std::isdigit(static_cast<unsigned char>(c)),
                  "episode selection '{}': '{}' is not a non-negative integer", whole, text);
  }
  TRAJCAT_CHECK(text.size() <= 15, "episode selection '{}': index '{}' too large", whole, text);
  return std::stoll(text);
}

std::string trim(const std::string& s) {
  size_t b = s.find_first_not_of(" \t");
  size_t e = s.find_last_not_of(" \t");
  return b == std::string::npos ? std::string() : s.substr(b, e - b + 1);
}

}  // namespace

EpisodeSelection EpisodeSelection::parse(const std::string& text) {
  EpisodeSelection sel;
  if (trim(text).empty() || trim(text) == "all") return sel;
  size_t start = 0;
  while (start <= text.size()) {
    size_t comma = text.find(',', start);
    std::string item =
        trim(text.substr(start, comma == std::string::npos ? std::string::npos : comma - start));
    size_t dash = item.find('-');
    int64_t a, b;
    if (dash == std::string::npos) {
      a = b = parse_index(item, text);
    } else {
      a = parse_index(trim(item.substr(0, dash)), text);
      b = parse_index(trim(item.substr(dash + 1)), text);
      TRAJCAT_CHECK(b >= a, "episode selection '{}': range {}-{} ends before it starts", text, a,
                    b);
    }
    sel.ranges_.emplace_back(a, b);
    if (comma == std::string::npos) break;
    start = comma + 1;
  }
  return sel;
}

bool EpisodeSelection::contains(int64_t index) const {
  if (ranges_.empty()) return true;
  for (const auto& [a, b] : ranges_) {
    if (index >= a && index <= b) return true;
  }
  return false;
}

void EpisodeSelection::check_within(int64_t available, const std::string& where) const {
  for (const auto& [a, b] : ranges_) {
    TRAJCAT_CHECK(b < available, "{}: episode selection {} asks for episode {} but only {} exist",
                  where, to_string(), b, available);
  }
}

std::string EpisodeSelection::to_string() const {
  if (ranges_.empty()) return "all";
  std::string out;
  for (const auto& [a, b] : ranges_) {
    if (!out.empty()) out += ",";
    out += a == b ? std::to_string(a) : std::to_string(a) + "-" + std::to_string(b);
  }
  return out;
}

}  // namespace trajcat::data
