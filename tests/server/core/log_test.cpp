#include "log.h"

#include <gtest/gtest.h>

#include <algorithm>

namespace grasp {
namespace {

TEST(LogTest, JsonEscapeKeepsALineOneValidJsonString) {
  EXPECT_EQ(json_escape("plain text"), "plain text");
  EXPECT_EQ(json_escape("say \"hi\" \\ bye"), "say \\\"hi\\\" \\\\ bye");
  EXPECT_EQ(json_escape("two\nlines\ttab"), "two\\nlines\\u0009tab");
  EXPECT_EQ(json_escape(std::string("nul\0byte", 8)), "nul\\u0000byte");
}

TEST(LogTest, JsonEscapeKeepsUtf8AndReplacesBrokenBytes) {
  // Hex escapes run on through hex digits, hence the split literals.
  EXPECT_EQ(json_escape("ma\xc3\xb1"
                        "ana \xe2\x9c\x8b"),
            "ma\xc3\xb1"
            "ana \xe2\x9c\x8b");
  EXPECT_EQ(json_escape("bad \xff byte"), "bad \\ufffd byte");
  EXPECT_EQ(json_escape("cut \xe2\x9c"), "cut \\ufffd\\ufffd");
  EXPECT_EQ(json_escape("overlong \xc0\xaf"), "overlong \\ufffd\\ufffd");
}

// What one log_event() call writes to stderr.
std::string logged(const std::string& message, const std::vector<LogField>& fields) {
  testing::internal::CaptureStderr();
  log_event(LogLevel::kInfo, message, fields);
  return testing::internal::GetCapturedStderr();
}

TEST(LogTest, ControlCharactersInATextLineCannotForgeAnotherLine) {
  set_log_format(LogFormat::kText);
  // A request for /v1/objects/mug%0D%0A2026-...: httplib hands the handler the decoded path.
  const std::string forged = "2026-12-17T00:00:00.000Z info request path=/admin status=200";
  const std::string text =
      logged("request", {{"path", "/v1/objects/mug\r\n" + forged}, {"status", "404", true}});
  EXPECT_EQ(std::count(text.begin(), text.end(), '\n'), 1) << text;
  EXPECT_EQ(text.find('\r'), std::string::npos) << text;
  EXPECT_NE(text.find(" path=/v1/objects/mug\\r\\n" + forged + " status=404\n"), std::string::npos)
      << text;
  // The message and every other control byte are escaped too; a backslash doubles, so an
  // escape in the log always means a byte that was there.
  const std::string other = logged(std::string("a\nb\tc\x1b[31m\0d\x7f\\e", 15), {});
  EXPECT_NE(other.find(" info a\\nb\\tc\\x1b[31m\\x00d\\x7f\\\\e\n"), std::string::npos) << other;
}

// A client's bytes that are not UTF-8 are written as escapes; UTF-8 stays as it is.
TEST(LogTest, ATextLineEscapesBytesThatAreNotUtf8) {
  set_log_format(LogFormat::kText);
  const std::string text = logged("request", {{"path",
                                               "/v1/objects/\"\xff"
                                               "ma\xc3\xb1"
                                               "ana \xe2\x9c"}});
  EXPECT_NE(text.find(" path=/v1/objects/\"\\xff"
                      "ma\xc3\xb1"
                      "ana \\xe2\\x9c\n"),
            std::string::npos)
      << text;
}

}  // namespace
}  // namespace grasp
