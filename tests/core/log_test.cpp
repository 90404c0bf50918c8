#include "log.h"

#include <gtest/gtest.h>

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

}  // namespace
}  // namespace grasp
