#pragma once

#include <chrono>
#include <map>
#include <string>
#include <vector>

namespace grasp::bench {

using Clock = std::chrono::steady_clock;

struct LoadResult {
  std::vector<double> latencies_ms;  // of the 2xx answers, in completion order
  std::map<int, long> statuses;      // answers by status; 0 counts transport failures
  double seconds = 0.0;              // from the first request sent to the last answer
};

// Keeps N HTTP/1.1 keep-alive connections to 127.0.0.1 busy from one thread (non-blocking
// sockets, edge-triggered epoll): one request in flight per connection, the next sent as soon as
// the answer is read. One thread rather than one per connection, so that the generator spends
// little CPU per request and the server it shares the machine with is what is measured. A failed
// request (refused, reset, timed out, malformed) is counted, not retried, and its connection is
// reopened for the next one; a `Connection: close` answer is honoured the same way.
class LoadDriver {
 public:
  LoadDriver(int port, int connections, std::chrono::milliseconds timeout);
  ~LoadDriver();
  LoadDriver(const LoadDriver&) = delete;
  LoadDriver& operator=(const LoadDriver&) = delete;

  // Sends requests[i % size] (complete bytes) for i = 0, 1, ... until `budget` requests were
  // started or `deadline` passed, then waits for those in flight. Connections stay open between
  // runs, so a warm-up run leaves them ready.
  LoadResult run(const std::vector<std::string>& requests, long budget, Clock::time_point deadline);

  // Connections opened so far.
  long connects() const { return connects_; }

 private:
  struct Connection;
  bool open(Connection& c);
  void close(Connection& c);
  // Moves `c` along after its socket became ready; false when its request finished (or failed).
  bool advance(Connection& c, LoadResult& result);
  void finish(Connection& c, int status, LoadResult& result);

  int port_;
  std::chrono::milliseconds timeout_;
  int epoll_ = -1;
  long connects_ = 0;
  std::vector<Connection> connections_;
};

}  // namespace grasp::bench
