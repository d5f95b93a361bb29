#pragma once
/// Parsing of list-valued flags: "10,16.7,25,50".

#include <string>
#include <vector>

#include <nlohmann/json.hpp>

namespace trajcat::cli {

/// Comma-separated numbers; throws trajcat::Error naming `flag` on anything else.
std::vector<double> parse_number_list(const std::string& text, const std::string& flag);
/// Comma-separated names ("lift,stack"); empty items are dropped.
std::vector<std::string> parse_string_list(const std::string& text);
/// "--set key=value" items as one JSON object: a value is parsed as JSON when it parses
/// (numbers, true/false), else kept as a string. Throws trajcat::Error on an item without '='.
nlohmann::json parse_overrides(const std::vector<std::string>& sets);

}  // namespace trajcat::cli
