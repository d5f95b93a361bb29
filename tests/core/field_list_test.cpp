// One field list drives a config's JSON form, its reading with errors, and its names.
#include "trajcat/core/field_list.h"

#include <gtest/gtest.h>

#include "support/test_support.h"

namespace trajcat::fieldtest {

using nlohmann::json;

enum class Mode { kFast, kExact };
constexpr fields::Choice<Mode> kModes[] = {{Mode::kFast, "fast"}, {Mode::kExact, "exact"}};

struct Stream {
  std::string name;
  int64_t dim = 0;
};

struct Inner {
  double tau = 0.5;
  int steps = 10;
};

struct Config {
  bool on = false;
  int64_t count = 4;
  uint64_t seed = 0;
  double rate = 20.0;
  std::string label = "a";
  Mode mode = Mode::kFast;
  std::vector<double> rates{10, 20};
  std::vector<Stream> streams;
  Inner inner;
  json extra = json::object();
};

template <class Self, class Fields>
fields::For<Self, Stream> visit_fields(Self& s, Fields& f) {
  f("name", s.name);
  f("dim", s.dim);
}

template <class Self, class Fields>
fields::For<Self, Inner> visit_fields(Self& s, Fields& f) {
  f("tau", s.tau);
  f("steps", s.steps);
}

template <class Self, class Fields>
fields::For<Self, Config> visit_fields(Self& c, Fields& f) {
  f("on", c.on);
  f("count", c.count);
  f("seed", c.seed);
  f("rate", c.rate);
  f("label", c.label);
  f("mode", c.mode, kModes);
  f("rates", c.rates);
  f("streams", c.streams);
  f("inner", c.inner);
  f("extra", c.extra);
}

std::string error_reading(const json& j, fields::MissingKeys missing = fields::MissingKeys::kKeep) {
  return testing::error_of([&] {
    Config c;
    fields::read_json(c, j, "test config", fields::UnknownKeys::kError, missing);
  });
}

TEST(FieldList, RoundTripsEveryKindOfField) {
  Config c;
  c.on = true;
  c.count = -3;
  c.seed = 18446744073709551615ull;
  c.rate = 12.5;
  c.label = "b";
  c.mode = Mode::kExact;
  c.rates = {8, 64};
  c.streams = {{"eef_pos", 3}, {"gripper", 1}};
  c.inner = {0.25, 3};
  c.extra = {{"latent_norm", "none"}};
  const json j = fields::to_json(c);
  EXPECT_EQ(j["mode"], "exact");
  EXPECT_EQ(j["streams"][1]["name"], "gripper");
  EXPECT_EQ(j["inner"]["steps"], 3);

  Config back;
  fields::read_json(back, json::parse(j.dump()), "test config");
  EXPECT_EQ(fields::to_json(back), j);
  EXPECT_EQ(back.seed, c.seed);
  EXPECT_EQ(back.mode, Mode::kExact);
}

TEST(FieldList, KeysPresentOverrideTheRestKeepTheirValues) {
  Config c;
  fields::read_json(c, json{{"count", 7.0}, {"on", "on"}, {"inner", {{"tau", 0.1}}}}, "t");
  EXPECT_EQ(c.count, 7);  // an integral number is an integer
  EXPECT_TRUE(c.on);
  EXPECT_DOUBLE_EQ(c.inner.tau, 0.1);
  EXPECT_EQ(c.inner.steps, 10);
  EXPECT_EQ(c.label, "a");
}

TEST(FieldList, ErrorsNameTheFieldAndWhatItAccepts) {
  std::string e = error_reading({{"cout", 4}});
  EXPECT_NE(e.find("test config: unknown field 'cout'"), std::string::npos) << e;
  EXPECT_NE(e.find("valid: on, count, seed, rate, label, mode, rates, streams, inner, extra"),
            std::string::npos)
      << e;
  e = error_reading({{"inner", {{"tau", 1}, {"stesp", 2}}}});
  EXPECT_NE(e.find("unknown field 'inner.stesp' (did you mean 'steps'? valid: tau, steps)"),
            std::string::npos)
      << e;
  e = error_reading({{"zzzzzz", 1}});
  EXPECT_NE(e.find("unknown field 'zzzzzz' (valid: on,"), std::string::npos) << e;
  e = error_reading({{"mode", "slow"}});
  EXPECT_NE(e.find("mode must be one of fast, exact, got \"slow\""), std::string::npos) << e;
  e = error_reading({{"count", 2.5}});
  EXPECT_NE(e.find("field 'count' must be an integer, got 2.5"), std::string::npos) << e;
  e = error_reading({{"count", "4"}});
  EXPECT_NE(e.find("field 'count' must be an integer"), std::string::npos) << e;
  e = error_reading({{"seed", -1}});
  EXPECT_NE(e.find("field 'seed'"), std::string::npos) << e;
  e = error_reading({{"streams", {{{"name", "a"}, {"dim", 1}}, {{"name", "b"}, {"dim", "x"}}}}});
  EXPECT_NE(e.find("field 'streams[1].dim' must be an integer"), std::string::npos) << e;
  e = error_reading({{"on", "yes"}});
  EXPECT_NE(e.find("field 'on' must be true/false or \"on\"/\"off\""), std::string::npos) << e;
  e = error_reading({{"inner", {{"steps", 1e12}}}});
  EXPECT_NE(e.find("field 'inner.steps' must be in"), std::string::npos) << e;
  e = error_reading({{"extra", 3}});
  EXPECT_NE(e.find("field 'extra' must be a JSON object"), std::string::npos) << e;
  e = error_reading(json::array());
  EXPECT_NE(e.find("test config: expected a JSON object"), std::string::npos) << e;
  e = error_reading({{"count", std::string(5000, 'x')}});
  EXPECT_LT(e.size(), 300u) << e;
}

TEST(FieldList, MissingFieldsAreErrorsWhenRequired) {
  json j = fields::to_json(Config{});
  j["inner"].erase("tau");
  const std::string e = error_reading(j, fields::MissingKeys::kError);
  EXPECT_NE(e.find("field 'inner.tau' is missing"), std::string::npos) << e;
  EXPECT_EQ(error_reading(j), "");
}

TEST(FieldList, UnknownKeysCanBeIgnored) {
  Config c;
  fields::read_json(c, json{{"count", 9}, {"not_mine", 1}}, "t", fields::UnknownKeys::kIgnore);
  EXPECT_EQ(c.count, 9);
}

TEST(FieldList, NamesAndChoices) {
  EXPECT_EQ(fields::names<Inner>(), (std::vector<std::string>{"tau", "steps"}));
  EXPECT_STREQ(fields::name_of(Mode::kExact, kModes), "exact");
  EXPECT_EQ(fields::parse_choice("fast", kModes, "t", "mode"), Mode::kFast);
  EXPECT_EQ(fields::joined_names(kModes), "fast, exact");
}

}  // namespace trajcat::fieldtest
