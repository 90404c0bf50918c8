#pragma once

#include <sstream>
#include <string>

namespace grasp::test {

// The value of the sample line `series` (name plus labels exactly) in a /metrics text, or -1
// when absent.
inline double sample(const std::string& text, const std::string& series) {
  std::istringstream lines(text);
  for (std::string line; std::getline(lines, line);) {
    if (line.rfind(series + " ", 0) == 0) return std::stod(line.substr(series.size() + 1));
  }
  return -1;
}

}  // namespace grasp::test
