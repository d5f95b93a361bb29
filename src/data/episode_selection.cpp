#include "trajcat/data/episode_selection.h"

#include <algorithm>
#include <cctype>

#include "trajcat/core/error.h"
#include "trajcat/core/message_text.h"

namespace trajcat::data {
namespace {

int64_t parse_index(const std::string& text, const std::string& whole) {
  TRAJCAT_CHECK(!text.empty(), "episode selection '{}': empty index", printable(whole, 60));
  for (char c : text) {
    TRAJCAT_CHECK(std::isdigit(static_cast<unsigned char>(c)),
                  "episode selection '{}': '{}' is not a non-negative integer",
                  printable(whole, 60), printable(text, 20));
  }
  TRAJCAT_CHECK(text.size() <= 15, "episode selection '{}': index '{}' too large",
                printable(whole, 60), printable(text, 20));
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
      TRAJCAT_CHECK(b >= a, "episode selection '{}': range {}-{} ends before it starts",
                    printable(text, 60), a, b);
    }
    sel.ranges_.emplace_back(a, b);
    if (comma == std::string::npos) break;
    start = comma + 1;
  }
  // An index listed twice is almost always a typo ("0,0,0" meant "0-9"?): refuse it rather
  // than quietly selecting fewer episodes than the list suggests.
  std::vector<std::pair<int64_t, int64_t>> sorted = sel.ranges_;
  std::sort(sorted.begin(), sorted.end());
  for (size_t i = 1; i < sorted.size(); ++i) {
    TRAJCAT_CHECK(sorted[i].first > sorted[i - 1].second,
                  "episode selection '{}': episode {} is selected twice", printable(text, 60),
                  sorted[i].first);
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
