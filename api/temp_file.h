#pragma once

#include <string>
#include <string_view>

namespace grasp::api {

// A private file (mode 0600, in $TMPDIR or /tmp) holding `bytes`, removed when this is destroyed,
// however the request ends: OpenCV 4.6's VideoCapture reads only files. internal when it cannot
// be written in full (nothing is left behind then either).
class TempFile {
 public:
  explicit TempFile(std::string_view bytes);
  ~TempFile();
  TempFile(const TempFile&) = delete;
  TempFile& operator=(const TempFile&) = delete;

  const std::string& path() const { return path_; }

 private:
  std::string path_;
};

}  // namespace grasp::api
