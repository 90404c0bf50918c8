#include "utc_time.h"

#include <gtest/gtest.h>

#include <regex>

namespace grasp {
namespace {

TEST(UtcTime, IsIso8601InSecondsOrMilliseconds) {
  EXPECT_TRUE(std::regex_match(utc_now(), std::regex(R"(\d{4}-\d\d-\d\dT\d\d:\d\d:\d\dZ)")))
      << utc_now();
  const std::string precise = utc_now(TimePrecision::kMilliseconds);
  EXPECT_TRUE(std::regex_match(precise, std::regex(R"(\d{4}-\d\d-\d\dT\d\d:\d\d:\d\d\.\d{3}Z)")))
      << precise;
}

}  // namespace
}  // namespace grasp
