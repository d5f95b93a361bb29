#pragma once
/// Parsing of list-valued flags: "10,16.7,25,50".

#include <string>
#include <vector>

namespace trajcat::cli {

/// Comma-separated numbers; throws trajcat::Error naming `flag` on anything else.
std::vector<double> parse_number_list(const std::string& text, const std::string& flag);

}  // namespace trajcat::cli
