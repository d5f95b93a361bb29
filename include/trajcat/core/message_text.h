#pragma once
/// Making untrusted text safe to put in a one-line error message: values from files and
/// command lines can be huge, multi-line or not UTF-8.

#include <cstddef>
#include <string>
#include <string_view>

#include <exception>

namespace trajcat {

/// `text` with control characters and bytes that are not valid UTF-8 written as \xNN (so a
/// message never shows mojibake or breaks the line), and the middle elided ("…(N bytes)…")
/// when the result would be longer than `max_chars`.
std::string printable(std::string_view text, size_t max_chars = 60);

/// One sentence for an exception of nlohmann::json without its "[json.exception…]" prefix or
/// the raw bytes it quotes: "syntax error at byte 37", "type must be number, but is string".
/// (Takes any exception so this header needs no JSON library; others are escaped and elided.)
std::string describe_json_error(const std::exception& error);

}  // namespace trajcat
