#include "trajcat/core/message_text.h"

#include <fmt/format.h>
#include <nlohmann/json.hpp>

namespace trajcat {
namespace {

/// Length of the valid UTF-8 sequence starting at text[i], or 0 when it is not one.
size_t utf8_length(std::string_view text, size_t i) {
  const auto c = static_cast<unsigned char>(text[i]);
  size_t n = c >= 0xF0 && c <= 0xF4   ? 4
             : c >= 0xE0 && c <= 0xEF ? 3
             : c >= 0xC2 && c < 0xE0  ? 2
                                      : 0;
  if (n == 0 || i + n > text.size()) return 0;
  for (size_t k = 1; k < n; ++k) {
    if ((static_cast<unsigned char>(text[i + k]) & 0xC0) != 0x80) return 0;
  }
  return n;
}

std::string escape(std::string_view text) {
  std::string out;
  out.reserve(text.size());
  for (size_t i = 0; i < text.size();) {
    const auto c = static_cast<unsigned char>(text[i]);
    if (c >= 0x20 && c < 0x7F) {
      out += static_cast<char>(c);
      ++i;
    } else if (size_t n = c >= 0x80 ? utf8_length(text, i) : 0; n > 0) {
      out.append(text.substr(i, n));
      i += n;
    } else {
      out += fmt::format("\\x{:02x}", c);
      ++i;
    }
  }
  return out;
}

/// Cuts at most `n` bytes off the front without splitting a UTF-8 sequence or an escape.
size_t safe_cut(const std::string& s, size_t n) {
  while (n > 0 && n < s.size() && (static_cast<unsigned char>(s[n]) & 0xC0) == 0x80) --n;
  return n;
}

}  // namespace

std::string printable(std::string_view text, size_t max_chars) {
  std::string out = escape(text);
  if (out.size() <= max_chars || max_chars < 24) return out;
  const std::string marker = fmt::format("…({} bytes)…", text.size());
  const size_t keep = max_chars > marker.size() ? max_chars - marker.size() : 0;
  const size_t head = safe_cut(out, keep * 2 / 3);
  size_t tail_start = out.size() - (keep - head);
  while (tail_start < out.size() && (static_cast<unsigned char>(out[tail_start]) & 0xC0) == 0x80) {
    ++tail_start;
  }
  return out.substr(0, head) + marker + out.substr(tail_start);
}

std::string describe_json_error(const std::exception& error) {
  if (const auto* parse = dynamic_cast<const nlohmann::json::parse_error*>(&error)) {
    return fmt::format("syntax error at byte {}", parse->byte);
  }
  std::string what = error.what();
  if (what.rfind("[json.exception.", 0) == 0) {
    size_t close = what.find("] ");
    if (close != std::string::npos) what = what.substr(close + 2);
  }
  return printable(what, 120);
}

}  // namespace trajcat
