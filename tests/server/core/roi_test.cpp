#include "roi.h"

#include <gtest/gtest.h>

#include "error.h"

namespace grasp {
namespace {

TEST(ParseRoi, ReadsFourIntegers) {
  const Roi roi = parse_roi("10,20,30,40");
  EXPECT_EQ(roi.x, 10);
  EXPECT_EQ(roi.y, 20);
  EXPECT_EQ(roi.width, 30);
  EXPECT_EQ(roi.height, 40);
  EXPECT_EQ(parse_roi("-5,0,8,8").x, -5);
}

TEST(ParseRoi, RefusesAnythingElse) {
  for (const char* text : {"", "1,2,3", "1,2,3,4,5", "1,2,3,x", "1;2;3;4", "1,2,3,4 ", "a,b,c,d",
                           "1.5,2,3,4", "99999999999,0,1,1", "1,,3,4"}) {
    try {
      parse_roi(text);
      ADD_FAILURE() << "accepted '" << text << "'";
    } catch (const Error& e) {
      EXPECT_EQ(e.code(), ErrorCode::kInvalidInput) << text;
      EXPECT_NE(std::string(e.what()).find("roi"), std::string::npos);
    }
  }
}

}  // namespace
}  // namespace grasp
