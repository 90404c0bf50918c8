#include "utc_time.h"

#include <chrono>
#include <cstdio>
#include <ctime>

namespace grasp {

std::string utc_now(TimePrecision precision) {
  const auto now = std::chrono::system_clock::now();
  const std::time_t seconds = std::chrono::system_clock::to_time_t(now);
  std::tm utc{};
  gmtime_r(&seconds, &utc);
  char stamp[40];
  const std::size_t length = std::strftime(stamp, sizeof stamp, "%Y-%m-%dT%H:%M:%S", &utc);
  if (precision == TimePrecision::kSeconds) {
    std::snprintf(stamp + length, sizeof stamp - length, "Z");
  } else {
    const auto millis =
        std::chrono::duration_cast<std::chrono::milliseconds>(now.time_since_epoch()).count() %
        1000;
    std::snprintf(stamp + length, sizeof stamp - length, ".%03dZ", static_cast<int>(millis));
  }
  return stamp;
}

}  // namespace grasp
