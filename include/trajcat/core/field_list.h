#pragma once
/// One field list per config, in the manner of Drake's `Serialize(Archive*)`. A config names
/// each of its fields once, in a function template in its namespace (usually `static` in its
/// .cpp; fields::For picks the config, so one file can list several):
///
///   template <class Self, class Fields>      // Self: Config or const Config
///   static fields::For<Self, Config> visit_fields(Self& c, Fields& f) {
///     f("lr", c.lr);                         // bool, integers, double, string, JSON object,
///     f("mode", c.mode, kModeNames);         // an enum with its names (fields::Choice table)
///     f("flow", c.flow);                     // a struct with its own visit_fields
///     f("obs", c.obs);                       // a vector of any of these
///   }
///
/// and everything else comes from that list: fields::to_json(c); fields::read_json(c, j, what)
/// (the keys present override the values held; an unknown key, a wrong type, a non-integral
/// count or an unknown enum name is a trajcat::Error naming `what`, the field and what it
/// accepts, never a silent default); fields::names<Config>() for "valid: …" lists.
///
/// Booleans read true/false or "on"/"off"; integers read JSON integers or integral numbers;
/// a JSON field must hold an object.

#include <cmath>
#include <cstdint>
#include <limits>
#include <string>
#include <type_traits>
#include <vector>

#include <nlohmann/json.hpp>

#include "trajcat/core/error.h"
#include "trajcat/core/message_text.h"

namespace trajcat::fields {

/// The return type of a visit_fields for Config: void when Self is Config or const Config.
template <class Self, class Config>
using For = std::enable_if_t<std::is_same_v<std::remove_const_t<Self>, Config>>;

/// One name of an enum field: {Mode::kFast, "fast"}.
template <class E>
struct Choice {
  E value;
  const char* name;
};

/// The name of `value` in `names`; fails on a value without one (a programming error).
template <class E, size_t N>
const char* name_of(E value, const Choice<E> (&names)[N]) {
  for (const auto& c : names) {
    if (c.value == value) return c.name;
  }
  fail("enum value {} has no name", static_cast<int64_t>(value));
}

/// "a, b, c" of `names`.
template <class E, size_t N>
std::string joined_names(const Choice<E> (&names)[N]) {
  std::string out;
  for (const auto& c : names) out += (out.empty() ? "" : ", ") + std::string(c.name);
  return out;
}

/// The enum called `text` in `names`; throws trajcat::Error "`what`: `field` must be one of …".
template <class E, size_t N>
E parse_choice(const std::string& text, const Choice<E> (&names)[N], const std::string& what,
               const std::string& field) {
  for (const auto& c : names) {
    if (text == c.name) return c.value;
  }
  fail("{}: {} must be one of {}, got \"{}\"", what, field, joined_names(names), printable(text));
}

/// What read_json does with keys the field list does not name.
enum class UnknownKeys { kError, kIgnore };
/// What read_json does with fields the JSON does not hold.
enum class MissingKeys { kKeep, kError };

namespace detail {

/// Writes every visited field into a JSON object.
class Writer {
 public:
  template <class T>
  void operator()(const char* key, const T& value) {
    out[key] = encode(value);
  }
  template <class E, size_t N>
  void operator()(const char* key, const E& value, const Choice<E> (&names)[N]) {
    out[key] = name_of(value, names);
  }
  nlohmann::json out = nlohmann::json::object();

  template <class T>
  static nlohmann::json encode(const T& value) {
    if constexpr (std::is_arithmetic_v<T> || std::is_same_v<T, std::string> ||
                  std::is_same_v<T, nlohmann::json>) {
      return value;
    } else {
      Writer nested;
      visit_fields(value, nested);  // found by argument-dependent lookup in T's namespace
      return std::move(nested.out);
    }
  }
  template <class T>
  static nlohmann::json encode(const std::vector<T>& values) {
    nlohmann::json array = nlohmann::json::array();
    for (const auto& v : values) array.push_back(encode(v));
    return array;
  }
};

/// Collects the names of the visited fields.
class Names {
 public:
  template <class T>
  void operator()(const char* key, const T&) {
    names.emplace_back(key);
  }
  template <class E, size_t N>
  void operator()(const char* key, const E&, const Choice<E> (&)[N]) {
    names.emplace_back(key);
  }
  std::vector<std::string> names;
};

std::string join(const std::vector<std::string>& names);
[[noreturn]] void wrong_type(const std::string& what, const std::string& field,
                             const char* expected, const nlohmann::json& got);
bool read_bool(const nlohmann::json& v, const std::string& what, const std::string& field);
int64_t read_int(const nlohmann::json& v, const std::string& what, const std::string& field,
                 int64_t low, int64_t high);
uint64_t read_uint(const nlohmann::json& v, const std::string& what, const std::string& field);

/// Reads the visited fields present in a JSON object; see fields::read_json.
class Reader {
 public:
  Reader(const nlohmann::json& in, std::string what, std::string prefix, MissingKeys missing)
      : in_(in), what_(std::move(what)), prefix_(std::move(prefix)), missing_(missing) {}

  template <class T>
  void operator()(const char* key, T& value) {
    if (const nlohmann::json* v = find(key)) decode(*v, value, prefix_ + key);
  }
  template <class E, size_t N>
  void operator()(const char* key, E& value, const Choice<E> (&names)[N]) {
    const nlohmann::json* v = find(key);
    if (v == nullptr) return;
    if (!v->is_string()) wrong_type(what_, prefix_ + key, "a string", *v);
    value = parse_choice(v->get<std::string>(), names, what_, prefix_ + key);
  }
  /// Fails on a key of the object that no visited field named (UnknownKeys::kError).
  void check_unknown() const;

 private:
  const nlohmann::json* find(const char* key) {
    seen_.emplace_back(key);
    auto it = in_.find(key);
    if (it != in_.end()) return &*it;
    TRAJCAT_CHECK(missing_ == MissingKeys::kKeep, "{}: field '{}{}' is missing", what_, prefix_,
                  key);
    return nullptr;
  }
  void decode(const nlohmann::json& v, bool& out, const std::string& f) {
    out = read_bool(v, what_, f);
  }
  void decode(const nlohmann::json& v, int64_t& out, const std::string& f) {
    out = read_int(v, what_, f, std::numeric_limits<int64_t>::min(),
                   std::numeric_limits<int64_t>::max());
  }
  void decode(const nlohmann::json& v, int& out, const std::string& f) {
    out = static_cast<int>(
        read_int(v, what_, f, std::numeric_limits<int>::min(), std::numeric_limits<int>::max()));
  }
  void decode(const nlohmann::json& v, uint64_t& out, const std::string& f) {
    out = read_uint(v, what_, f);
  }
  void decode(const nlohmann::json& v, double& out, const std::string& f) {
    if (!v.is_number()) wrong_type(what_, f, "a number", v);
    out = v.get<double>();
  }
  void decode(const nlohmann::json& v, std::string& out, const std::string& f) {
    if (!v.is_string()) wrong_type(what_, f, "a string", v);
    out = v.get<std::string>();
  }
  void decode(const nlohmann::json& v, nlohmann::json& out, const std::string& f) {
    if (!v.is_object()) wrong_type(what_, f, "a JSON object", v);
    out = v;
  }
  template <class T>
  void decode(const nlohmann::json& v, std::vector<T>& out, const std::string& f) {
    if (!v.is_array()) wrong_type(what_, f, "an array", v);
    std::vector<T> values(v.size());
    for (size_t i = 0; i < v.size(); ++i)
      decode(v[i], values[i], f + "[" + std::to_string(i) + "]");
    out = std::move(values);
  }
  template <class T>
  void decode(const nlohmann::json& v, T& out, const std::string& f) {
    static_assert(std::is_class_v<T>, "field type without a reader");
    if (!v.is_object()) wrong_type(what_, f, "a JSON object", v);
    Reader nested(v, what_, f + ".", missing_);
    visit_fields(out, nested);
    nested.check_unknown();
  }

  const nlohmann::json& in_;
  std::string what_;
  std::string prefix_;
  MissingKeys missing_;
  std::vector<std::string> seen_;
};

}  // namespace detail

/// Every field of `config` as a JSON object (enums as their names).
template <class Config>
nlohmann::json to_json(const Config& config) {
  detail::Writer w;
  visit_fields(config, w);
  return std::move(w.out);
}

/// Overrides the fields of `config` that `json` holds; errors name `what` ("CAT config").
template <class Config>
void read_json(Config& config, const nlohmann::json& json, const std::string& what,
               UnknownKeys unknown = UnknownKeys::kError,
               MissingKeys missing = MissingKeys::kKeep) {
  TRAJCAT_CHECK(json.is_object(), "{}: expected a JSON object, got {}", what,
                printable(json.dump()));
  detail::Reader r(json, what, "", missing);
  visit_fields(config, r);
  if (unknown == UnknownKeys::kError) r.check_unknown();
}

/// The field names of Config, in list order.
template <class Config>
std::vector<std::string> names() {
  const Config defaults{};
  detail::Names n;
  visit_fields(defaults, n);
  return n.names;
}

}  // namespace trajcat::fields
