#include "http_connection.h"

#include <arpa/inet.h>
#include <netinet/in.h>
#include <netinet/tcp.h>
#include <sys/socket.h>
#include <sys/time.h>
#include <unistd.h>

#include <cctype>
#include <cstdlib>
#include <string_view>

namespace grasp::bench {
namespace {

constexpr std::size_t kMaxHeaderBytes = 64 * 1024;

bool iequals(std::string_view a, std::string_view b) {
  if (a.size() != b.size()) return false;
  for (std::size_t i = 0; i < a.size(); ++i) {
    if (std::tolower(static_cast<unsigned char>(a[i])) !=
        std::tolower(static_cast<unsigned char>(b[i]))) {
      return false;
    }
  }
  return true;
}

std::string_view trim(std::string_view s) {
  while (!s.empty() && (s.front() == ' ' || s.front() == '\t')) s.remove_prefix(1);
  while (!s.empty() && (s.back() == ' ' || s.back() == '\t' || s.back() == '\r'))
    s.remove_suffix(1);
  return s;
}

}  // namespace

HttpConnection::~HttpConnection() { close_now(); }

bool HttpConnection::connect_now() {
  fd_ = ::socket(AF_INET, SOCK_STREAM | SOCK_CLOEXEC, 0);
  if (fd_ < 0) return false;
  ++connects_;
  const int one = 1;
  // Requests are written whole in one send; Nagle would only hold the last segment back.
  ::setsockopt(fd_, IPPROTO_TCP, TCP_NODELAY, &one, sizeof one);
  timeval tv{};
  tv.tv_sec = static_cast<time_t>(timeout_.count() / 1000);
  tv.tv_usec = static_cast<suseconds_t>((timeout_.count() % 1000) * 1000);
  ::setsockopt(fd_, SOL_SOCKET, SO_RCVTIMEO, &tv, sizeof tv);
  ::setsockopt(fd_, SOL_SOCKET, SO_SNDTIMEO, &tv, sizeof tv);
  sockaddr_in address{};
  address.sin_family = AF_INET;
  address.sin_port = htons(static_cast<uint16_t>(port_));
  address.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  if (::connect(fd_, reinterpret_cast<const sockaddr*>(&address), sizeof address) != 0) {
    close_now();
    return false;
  }
  close_after_ = false;
  buffer_.clear();
  return true;
}

void HttpConnection::close_now() {
  if (fd_ >= 0) ::close(fd_);
  fd_ = -1;
  buffer_.clear();
}

bool HttpConnection::send_all(const std::string& bytes) {
  std::size_t sent = 0;
  while (sent < bytes.size()) {
    const ssize_t n = ::send(fd_, bytes.data() + sent, bytes.size() - sent, MSG_NOSIGNAL);
    if (n <= 0) return false;
    sent += static_cast<std::size_t>(n);
  }
  return true;
}

bool HttpConnection::fill(std::size_t size) {
  char chunk[64 * 1024];
  while (buffer_.size() < size) {
    const ssize_t n = ::recv(fd_, chunk, sizeof chunk, 0);
    if (n <= 0) return false;
    buffer_.append(chunk, static_cast<std::size_t>(n));
  }
  return true;
}

bool HttpConnection::read_chunked_body(std::size_t start) {
  std::size_t at = start;
  for (;;) {
    std::size_t eol;
    while ((eol = buffer_.find("\r\n", at)) == std::string::npos) {
      if (buffer_.size() - at > 1024 || !fill(buffer_.size() + 1)) return false;
    }
    const std::size_t size = std::strtoul(buffer_.c_str() + at, nullptr, 16);
    at = eol + 2;
    if (size == 0) {
      // No trailers are expected: the last chunk is followed by an empty line.
      if (!fill(at + 2)) return false;
      buffer_.erase(0, at + 2);
      return true;
    }
    if (!fill(at + size + 2)) return false;
    at += size + 2;
  }
}

int HttpConnection::read_response() {
  std::size_t header_end;
  while ((header_end = buffer_.find("\r\n\r\n")) == std::string::npos) {
    if (buffer_.size() > kMaxHeaderBytes || !fill(buffer_.size() + 1)) return 0;
  }
  const std::string_view head(buffer_.data(), header_end);
  if (head.size() < 12 || head.substr(0, 5) != "HTTP/") return 0;
  const int status = std::atoi(std::string(head.substr(9, 3)).c_str());
  if (status < 100) return 0;
  bool http10 = head.substr(0, 8) == "HTTP/1.0";
  bool keep_alive = false, chunked = false, has_length = false;
  std::size_t length = 0;
  std::size_t line = head.find("\r\n");
  while (line != std::string_view::npos) {
    const std::size_t next = head.find("\r\n", line + 2);
    const std::string_view field = head.substr(
        line + 2, next == std::string_view::npos ? std::string_view::npos : next - line - 2);
    const std::size_t colon = field.find(':');
    if (colon != std::string_view::npos) {
      const std::string_view name = trim(field.substr(0, colon));
      const std::string_view value = trim(field.substr(colon + 1));
      if (iequals(name, "content-length")) {
        has_length = true;
        length = std::strtoul(std::string(value).c_str(), nullptr, 10);
      } else if (iequals(name, "connection")) {
        if (iequals(value, "close")) close_after_ = true;
        if (iequals(value, "keep-alive")) keep_alive = true;
      } else if (iequals(name, "transfer-encoding")) {
        chunked = iequals(value, "chunked");
      }
    }
    line = next;
  }
  if (http10 && !keep_alive) close_after_ = true;
  const std::size_t body = header_end + 4;
  if (chunked) {
    if (!read_chunked_body(body)) return 0;
  } else if (has_length) {
    if (!fill(body + length)) return 0;
    buffer_.erase(0, body + length);
  } else {
    // Neither length nor chunks: the body runs to the end of the connection.
    while (fill(buffer_.size() + 1)) {
    }
    close_after_ = true;
    buffer_.clear();
  }
  return status;
}

int HttpConnection::exchange(const std::string& request) {
  if (fd_ < 0 && !connect_now()) return 0;
  // No retry: a request that fails is an error in the benchmark's count, not hidden.
  const int status = send_all(request) ? read_response() : 0;
  if (status == 0 || close_after_) close_now();
  return status;
}

}  // namespace grasp::bench
