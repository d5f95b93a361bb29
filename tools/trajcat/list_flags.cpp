#include "list_flags.h"

#include <cstdlib>

#include "trajcat/core/error.h"

namespace trajcat::cli {

std::vector<double> parse_number_list(const std::string& text, const std::string& flag) {
  std::vector<double> out;
  size_t start = 0;
  while (start <= text.size()) {
    size_t comma = text.find(',', start);
    std::string item =
        text.substr(start, comma == std::string::npos ? std::string::npos : comma - start);
    char* end = nullptr;
    double v = std::strtod(item.c_str(), &end);
    TRAJCAT_CHECK(!item.empty() && end && *end == '\0', "{} '{}': '{}' is not a number", flag, text,
                  item);
    out.push_back(v);
    if (comma == std::string::npos) break;
    start = comma + 1;
  }
  return out;
}

std::vector<std::string> parse_string_list(const std::string& text) {
  std::vector<std::string> out;
  size_t start = 0;
  while (start <= text.size()) {
    size_t comma = text.find(',', start);
    std::string item =
        text.substr(start, comma == std::string::npos ? std::string::npos : comma - start);
    if (!item.empty()) out.push_back(item);
    if (comma == std::string::npos) break;
    start = comma + 1;
  }
  return out;
}

nlohmann::json parse_overrides(const std::vector<std::string>& sets) {
  nlohmann::json out = nlohmann::json::object();
  for (const std::string& s : sets) {
    size_t eq = s.find('=');
    TRAJCAT_CHECK(eq != std::string::npos && eq > 0, "--set '{}': expected key=value", s);
    std::string key = s.substr(0, eq), value = s.substr(eq + 1);
    nlohmann::json parsed = nlohmann::json::parse(value, nullptr, /*allow_exceptions=*/false);
    out[key] = parsed.is_discarded() ? nlohmann::json(value) : parsed;
  }
  return out;
}

}  // namespace trajcat::cli
