#include "trajcat/core/message_text.h"

#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

namespace trajcat {
namespace {

TEST(MessageTextTest, EscapesControlAndInvalidUtf8Bytes) {
  EXPECT_EQ(printable("ok"), "ok");
  EXPECT_EQ(printable("a\nb"), "a\\x0ab");
  EXPECT_EQ(printable("Pick up \xe2\x80\x9cit\xe2\x80\x9d"), "Pick up \xe2\x80\x9cit\xe2\x80\x9d");
  EXPECT_EQ(printable("\"Pick up \xff\xfeh"), "\"Pick up \\xff\\xfeh");
  EXPECT_EQ(printable(std::string("a\0b", 3)), "a\\x00b");
}

TEST(MessageTextTest, ElidesTheMiddleOfLongValues) {
  std::string long_value(5000, 'v');
  std::string shown = printable(long_value, 80);
  EXPECT_LE(shown.size(), 90u);
  EXPECT_NE(shown.find("5000 bytes"), std::string::npos) << shown;
  EXPECT_EQ(shown.substr(0, 10), std::string(10, 'v'));
}

TEST(MessageTextTest, JsonErrorsWithoutLibraryPrefixOrRawBytes) {
  try {
    (void)nlohmann::json::parse("{\"task\": \"Pick up \xff\xfe");
    FAIL();
  } catch (const nlohmann::json::exception& e) {
    std::string d = describe_json_error(e);
    EXPECT_EQ(d.find("json.exception"), std::string::npos) << d;
    EXPECT_EQ(d.find('\xff'), std::string::npos) << d;
    EXPECT_NE(d.find("byte"), std::string::npos) << d;
  }
  try {
    (void)nlohmann::json::parse("{\"a\": 1}").at("a").get<std::string>();
    FAIL();
  } catch (const nlohmann::json::exception& e) {
    std::string d = describe_json_error(e);
    EXPECT_EQ(d.find("[json.exception"), std::string::npos) << d;
    EXPECT_NE(d.find("string"), std::string::npos) << d;
  }
}

}  // namespace
}  // namespace trajcat
