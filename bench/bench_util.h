#pragma once

#include <algorithm>
#include <cstdlib>
#include <filesystem>
#include <vector>

// What the benchmarks share besides the load driver.
namespace grasp::bench_util {

// The path an environment variable names, or `fallback` when it is unset or empty.
inline std::filesystem::path from_env(const char* variable, const char* fallback) {
  const char* value = std::getenv(variable);
  return value != nullptr && *value != '\0' ? std::filesystem::path(value)
                                            : std::filesystem::path(fallback);
}

// The upper median of `values`; 0 for none.
inline double median(std::vector<double> values) {
  if (values.empty()) return 0.0;
  std::sort(values.begin(), values.end());
  return values[values.size() / 2];
}

}  // namespace grasp::bench_util
