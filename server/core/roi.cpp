#include "roi.h"

#include <cerrno>
#include <cstdlib>

#include "error.h"

namespace grasp {
namespace {

[[noreturn]] void bad() {
  throw Error(ErrorCode::kInvalidInput, "roi must be four integers \"x,y,width,height\" in pixels");
}

constexpr long long kMaxSide = 100000;

}  // namespace

Roi make_roi(long long x, long long y, long long width, long long height) {
  for (long long side : {x, y, width, height}) {
    if (side < -kMaxSide || side > kMaxSide) bad();
  }
  return {static_cast<int>(x), static_cast<int>(y), static_cast<int>(width),
          static_cast<int>(height)};
}

Roi parse_roi(const std::string& text) {
  long values[4];
  const char* p = text.c_str();
  for (int i = 0; i < 4; ++i) {
    char* end = nullptr;
    errno = 0;
    values[i] = std::strtol(p, &end, 10);
    if (end == p || errno != 0) bad();
    p = end;
    if (i < 3) {
      if (*p != ',') bad();
      ++p;
    }
  }
  if (*p != '\0') bad();
  return make_roi(values[0], values[1], values[2], values[3]);
}

}  // namespace grasp
