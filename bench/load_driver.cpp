#include "load_driver.h"

#include <arpa/inet.h>
#include <netinet/in.h>
#include <netinet/tcp.h>
#include <sys/epoll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <cstdint>
#include <cstdlib>
#include <stdexcept>
#include <string_view>

namespace grasp::bench {
namespace {

constexpr std::size_t kMaxHeaderBytes = 64 * 1024;

bool iequals(std::string_view a, std::string_view b) {
  return a.size() == b.size() && std::equal(a.begin(), a.end(), b.begin(), [](char x, char y) {
           return std::tolower(static_cast<unsigned char>(x)) ==
                  std::tolower(static_cast<unsigned char>(y));
         });
}

std::string_view trim(std::string_view s) {
  while (!s.empty() && (s.front() == ' ' || s.front() == '\t')) s.remove_prefix(1);
  while (!s.empty() && (s.back() == ' ' || s.back() == '\t')) s.remove_suffix(1);
  return s;
}

enum class Parse { kIncomplete, kDone, kBad };

struct Parsed {
  Parse state = Parse::kIncomplete;
  int status = 0;
  bool close = false;  // the server will not take another request on this connection
};

// Where a chunked body that starts at `at` ends, or npos while it is incomplete; `bad` is set
// when it is malformed. No trailers are expected.
std::size_t chunked_end(const std::string& in, std::size_t at, bool& bad) {
  for (;;) {
    const std::size_t eol = in.find("\r\n", at);
    if (eol == std::string::npos) return std::string::npos;
    char* end = nullptr;
    const unsigned long size = std::strtoul(in.c_str() + at, &end, 16);
    if (end == in.c_str() + at) {
      bad = true;
      return std::string::npos;
    }
    at = eol + 2 + size + 2;
    if (at > in.size()) return std::string::npos;
    if (size == 0) return at;
  }
}

// Parses the response at the start of `in`; `at_eof`: the server closed the connection.
Parsed parse_response(const std::string& in, bool at_eof) {
  Parsed p;
  const std::size_t header_end = in.find("\r\n\r\n");
  if (header_end == std::string::npos) {
    if (at_eof || in.size() > kMaxHeaderBytes) p.state = Parse::kBad;
    return p;
  }
  const std::string_view head(in.data(), header_end);
  if (head.size() < 12 || head.substr(0, 5) != "HTTP/") {
    p.state = Parse::kBad;
    return p;
  }
  p.status = std::atoi(std::string(head.substr(9, 3)).c_str());
  bool keep_alive = false, chunked = false, has_length = false;
  std::size_t length = 0;
  for (std::size_t line = head.find("\r\n"); line != std::string_view::npos;) {
    const std::size_t next = head.find("\r\n", line + 2);
    const std::string_view field = head.substr(
        line + 2, next == std::string_view::npos ? std::string_view::npos : next - line - 2);
    line = next;
    const std::size_t colon = field.find(':');
    if (colon == std::string_view::npos) continue;
    const std::string_view name = trim(field.substr(0, colon));
    const std::string_view value = trim(field.substr(colon + 1));
    if (iequals(name, "content-length")) {
      has_length = true;
      length = std::strtoul(std::string(value).c_str(), nullptr, 10);
    } else if (iequals(name, "connection")) {
      p.close = p.close || iequals(value, "close");
      keep_alive = iequals(value, "keep-alive");
    } else if (iequals(name, "transfer-encoding")) {
      chunked = iequals(value, "chunked");
    }
  }
  if (head.substr(0, 8) == "HTTP/1.0" && !keep_alive) p.close = true;
  const std::size_t body = header_end + 4;
  bool complete;
  if (chunked) {
    bool bad = false;
    complete = chunked_end(in, body, bad) != std::string::npos;
    if (bad) p.state = Parse::kBad;
    if (bad) return p;
  } else if (has_length) {
    complete = in.size() >= body + length;
  } else {
    // Neither length nor chunks: the body runs to the end of the connection.
    complete = at_eof;
    p.close = true;
  }
  p.state = complete ? Parse::kDone : at_eof ? Parse::kBad : Parse::kIncomplete;
  if (p.status < 100) p.state = Parse::kBad;
  return p;
}

}  // namespace

struct LoadDriver::Connection {
  enum class State { kIdle, kConnecting, kSending, kReading };
  int fd = -1;
  uint32_t generation = 0;  // of `fd`, so that an event for a socket since closed is ignored
  State state = State::kIdle;
  const std::string* request = nullptr;
  std::size_t sent = 0;
  std::string in;
  Clock::time_point started;
};

LoadDriver::LoadDriver(int port, int connections, std::chrono::milliseconds timeout)
    : port_(port), timeout_(timeout), connections_(static_cast<std::size_t>(connections)) {
  epoll_ = ::epoll_create1(EPOLL_CLOEXEC);
  if (epoll_ < 0) throw std::runtime_error("epoll_create1 failed");
}

LoadDriver::~LoadDriver() {
  for (Connection& c : connections_) close(c);
  ::close(epoll_);
}

bool LoadDriver::open(Connection& c) {
  c.fd = ::socket(AF_INET, SOCK_STREAM | SOCK_NONBLOCK | SOCK_CLOEXEC, 0);
  if (c.fd < 0) return false;
  ++connects_;
  const int one = 1;
  // A request is written whole; Nagle would only hold its last segment back.
  ::setsockopt(c.fd, IPPROTO_TCP, TCP_NODELAY, &one, sizeof one);
  sockaddr_in address{};
  address.sin_family = AF_INET;
  address.sin_port = htons(static_cast<uint16_t>(port_));
  address.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  const int rc = ::connect(c.fd, reinterpret_cast<const sockaddr*>(&address), sizeof address);
  if (rc != 0 && errno != EINPROGRESS) {
    close(c);
    return false;
  }
  epoll_event event{};
  // Edge-triggered: every read drains the socket, so no readiness is missed.
  event.events = EPOLLIN | EPOLLOUT | EPOLLET;
  ++c.generation;
  event.data.u64 =
      static_cast<uint64_t>(c.generation) << 32 | static_cast<uint64_t>(&c - connections_.data());
  if (::epoll_ctl(epoll_, EPOLL_CTL_ADD, c.fd, &event) != 0) {
    close(c);
    return false;
  }
  c.state = rc == 0 ? Connection::State::kSending : Connection::State::kConnecting;
  return true;
}

void LoadDriver::close(Connection& c) {
  if (c.fd >= 0) ::close(c.fd);  // closing also removes it from the epoll set
  c.fd = -1;
}

void LoadDriver::finish(Connection& c, int status, LoadResult& result) {
  ++result.statuses[status];
  if (status >= 200 && status < 300) {
    result.latencies_ms.push_back(
        std::chrono::duration<double, std::milli>(Clock::now() - c.started).count());
  }
  if (status == 0) close(c);
  c.state = Connection::State::kIdle;
}

bool LoadDriver::advance(Connection& c, LoadResult& result) {
  using State = Connection::State;
  if (c.state == State::kConnecting) {
    int error = 0;
    socklen_t size = sizeof error;
    if (::getsockopt(c.fd, SOL_SOCKET, SO_ERROR, &error, &size) != 0 || error != 0) {
      finish(c, 0, result);
      return false;
    }
    c.state = State::kSending;
  }
  if (c.state == State::kSending) {
    while (c.sent < c.request->size()) {
      const ssize_t n =
          ::send(c.fd, c.request->data() + c.sent, c.request->size() - c.sent, MSG_NOSIGNAL);
      if (n > 0) {
        c.sent += static_cast<std::size_t>(n);
      } else if (n < 0 && (errno == EAGAIN || errno == EWOULDBLOCK)) {
        return true;  // wait for room in the send buffer
      } else {
        finish(c, 0, result);
        return false;
      }
    }
    c.state = State::kReading;
    return true;  // the answer comes with the next readiness
  }
  bool eof = false;
  char chunk[64 * 1024];
  for (;;) {
    const ssize_t n = ::recv(c.fd, chunk, sizeof chunk, 0);
    if (n > 0) {
      c.in.append(chunk, static_cast<std::size_t>(n));
    } else if (n == 0) {
      eof = true;
      break;
    } else if (errno == EAGAIN || errno == EWOULDBLOCK) {
      break;
    } else {
      finish(c, 0, result);
      return false;
    }
  }
  const Parsed parsed = parse_response(c.in, eof);
  if (parsed.state == Parse::kIncomplete) return true;
  if (parsed.state == Parse::kBad) {
    finish(c, 0, result);
    return false;
  }
  finish(c, parsed.status, result);
  if (parsed.close || eof) close(c);
  return false;
}

LoadResult LoadDriver::run(const std::vector<std::string>& requests, long budget,
                           Clock::time_point deadline) {
  LoadResult result;
  const auto start = Clock::now();
  long next = 0;
  long in_flight = 0;
  // Starts the next request on `c`; false when the run is over for it. A request whose
  // connection cannot be opened fails at once, and the next one is tried.
  const auto begin = [&](Connection& c) {
    while (next < budget && Clock::now() < deadline) {
      c.request = &requests[static_cast<std::size_t>(next++) % requests.size()];
      c.sent = 0;
      c.in.clear();
      c.started = Clock::now();
      if (c.fd < 0 && !open(c)) {
        finish(c, 0, result);
        continue;
      }
      if (c.state == Connection::State::kIdle) c.state = Connection::State::kSending;
      if (c.state == Connection::State::kConnecting || advance(c, result)) return true;
    }
    return false;
  };
  for (Connection& c : connections_) in_flight += begin(c) ? 1 : 0;

  epoll_event events[64];
  auto next_timeout_check = Clock::now();
  while (in_flight > 0) {
    const int n = ::epoll_wait(epoll_, events, 64, 100);
    for (int i = 0; i < n; ++i) {
      const uint64_t tag = events[i].data.u64;
      Connection& c = connections_[static_cast<std::size_t>(tag & 0xffffffffu)];
      if (c.state == Connection::State::kIdle || c.fd < 0 || c.generation != tag >> 32) continue;
      if (advance(c, result)) continue;
      if (!begin(c)) --in_flight;
    }
    const auto now = Clock::now();
    if (now < next_timeout_check) continue;
    next_timeout_check = now + std::chrono::milliseconds(100);
    for (Connection& c : connections_) {
      if (c.state == Connection::State::kIdle || now - c.started < timeout_) continue;
      finish(c, 0, result);
      if (!begin(c)) --in_flight;
    }
  }
  result.seconds = std::chrono::duration<double>(Clock::now() - start).count();
  return result;
}

}  // namespace grasp::bench
