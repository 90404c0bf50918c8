#include "number_text.h"

#include <gtest/gtest.h>

namespace grasp {
namespace {

TEST(NumberTextTest, AWholeFiniteNumberIsRead) {
  EXPECT_EQ(finite_number("0.25"), 0.25);
  EXPECT_EQ(finite_number("-3"), -3.0);
  EXPECT_EQ(finite_number("1e-3"), 1e-3);
  EXPECT_EQ(finite_number("0"), 0.0);
  EXPECT_EQ(finite_number(".5"), 0.5);
}

TEST(NumberTextTest, AnythingElseIsNotANumber) {
  for (const char* text :
       {"", " 1", "1 ", "+1", "1x", "0x10", "inf", "-inf", "nan", "1e999", "1,5", "--1", "."}) {
    EXPECT_FALSE(finite_number(text).has_value()) << "'" << text << "'";
  }
}

TEST(NumberTextTest, OnlyTheViewsCharactersAreRead) {
  const char text[] = "0.51";
  EXPECT_EQ(finite_number(std::string_view(text, 3)), 0.5);
}

}  // namespace
}  // namespace grasp
