#include "avi_frames.h"

#include <algorithm>
#include <cstdint>
#include <fstream>
#include <utility>

namespace grasp {
namespace {

// Reads the file's bytes at offsets, as a RIFF walk needs them (a short read gives false).
class FileBytes {
 public:
  explicit FileBytes(const std::string& path) : in_(path, std::ios::binary) {
    if (in_) {
      in_.seekg(0, std::ios::end);
      size_ = static_cast<std::uint64_t>(in_.tellg());
    }
  }
  std::uint64_t size() const { return size_; }
  bool read(std::uint64_t at, unsigned char* out, std::size_t n) {
    if (at + n > size_) return false;
    in_.clear();
    in_.seekg(static_cast<std::streamoff>(at));
    in_.read(reinterpret_cast<char*>(out), static_cast<std::streamsize>(n));
    return static_cast<std::size_t>(in_.gcount()) == n;
  }

 private:
  std::ifstream in_;
  std::uint64_t size_ = 0;
};

std::uint32_t little_endian(const unsigned char* p) {
  return p[0] | (p[1] << 8) | (p[2] << 16) | (static_cast<std::uint32_t>(p[3]) << 24);
}

bool is_sof(unsigned char marker) {
  // SOF0-SOF15 but DHT (C4), JPG (C8) and DAC (CC), which share the range.
  return marker >= 0xC0 && marker <= 0xCF && marker != 0xC4 && marker != 0xC8 && marker != 0xCC;
}

// The width and height a JPEG at [at, end) states in its SOF, found by walking its segments'
// lengths; nullopt when it is no JPEG or the SOF is not reached before the scan data.
std::optional<std::pair<int, int>> jpeg_size(FileBytes& file, std::uint64_t at, std::uint64_t end) {
  unsigned char b[9];
  if (!file.read(at, b, 2) || b[0] != 0xFF || b[1] != 0xD8) return std::nullopt;
  for (std::uint64_t pos = at + 2; pos + 4 <= end;) {
    if (!file.read(pos, b, 2) || b[0] != 0xFF) return std::nullopt;
    const unsigned char marker = b[1];
    if (marker == 0xFF) {  // a fill byte before the marker
      pos += 1;
      continue;
    }
    if (marker == 0x01 || (marker >= 0xD0 && marker <= 0xD8)) {  // markers without a length
      pos += 2;
      continue;
    }
    if (marker == 0xD9 || marker == 0xDA) return std::nullopt;  // the end, or scan data
    if (!file.read(pos + 2, b, 2)) return std::nullopt;
    const std::uint32_t length = (b[0] << 8) | b[1];
    if (length < 2) return std::nullopt;
    if (is_sof(marker)) {
      if (length < 7 || !file.read(pos + 4, b, 5)) return std::nullopt;
      return std::make_pair((b[3] << 8) | b[4], (b[1] << 8) | b[2]);
    }
    pos += 2 + length;
  }
  return std::nullopt;
}

class AviWalk {
 public:
  explicit AviWalk(FileBytes& file) : file_(file) {}

  // Walks the chunks in [at, end), into LIST chunks up to a few levels deep.
  void chunks(std::uint64_t at, std::uint64_t end, int depth) {
    unsigned char head[12];
    while (at + 8 <= end && file_.read(at, head, 8)) {
      const std::uint64_t data = at + 8;
      const std::uint64_t stop = std::min<std::uint64_t>(end, data + little_endian(head + 4));
      const std::string id(reinterpret_cast<const char*>(head), 4);
      if (id == "LIST") {
        if (depth < 4) chunks(data + 4, stop, depth + 1);
      } else if (id[2] == 'd' && (id[3] == 'c' || id[3] == 'b')) {
        if (auto size = jpeg_size(file_, data, stop)) note(size->first, size->second);
        ++video_chunks_;
      }
      at = stop + (stop & 1);  // chunks are padded to an even length
    }
  }

  std::optional<AviJpegFrame> largest() const { return largest_; }

 private:
  void note(int width, int height) {
    const auto pixels = [](const AviJpegFrame& f) {
      return static_cast<std::uint64_t>(f.width) * static_cast<std::uint64_t>(f.height);
    };
    const AviJpegFrame frame{video_chunks_, width, height};
    if (!largest_ || pixels(frame) > pixels(*largest_)) largest_ = frame;
  }

  FileBytes& file_;
  std::size_t video_chunks_ = 0;
  std::optional<AviJpegFrame> largest_;
};

}  // namespace

std::optional<AviJpegFrame> largest_avi_jpeg_frame(const std::string& path) {
  FileBytes file(path);
  AviWalk walk(file);
  unsigned char head[12];
  // The file is one RIFF "AVI " and, past 1 GiB (OpenDML), more RIFF "AVIX" after it.
  for (std::uint64_t at = 0; at + 12 <= file.size() && file.read(at, head, 12);) {
    if (std::string(reinterpret_cast<const char*>(head), 4) != "RIFF") break;
    const std::uint64_t end =
        std::min<std::uint64_t>(file.size(), at + 8 + little_endian(head + 4));
    walk.chunks(at + 12, end, 0);
    at = end + (end & 1);
  }
  return walk.largest();
}

}  // namespace grasp
