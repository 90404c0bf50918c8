#pragma once

#include <string>

namespace grasp {

enum class TimePrecision { kSeconds, kMilliseconds };

// The current UTC time in ISO 8601: "2026-01-01T00:00:00Z", or "2026-01-01T00:00:00.123Z".
std::string utc_now(TimePrecision precision = TimePrecision::kSeconds);

}  // namespace grasp
