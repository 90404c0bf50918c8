#pragma once

#include <chrono>
#include <string>

namespace grasp::bench {

// One HTTP/1.1 keep-alive connection to 127.0.0.1 on raw sockets: a load generator's client,
// lean enough that the server, not the client, is what a benchmark measures. Not thread-safe: one
// per client thread.
class HttpConnection {
 public:
  HttpConnection(int port, std::chrono::milliseconds timeout) : port_(port), timeout_(timeout) {}
  ~HttpConnection();
  HttpConnection(const HttpConnection&) = delete;
  HttpConnection& operator=(const HttpConnection&) = delete;

  // Sends `request` (complete bytes: request line, headers, body) and reads the whole response,
  // connecting first when there is no open connection. Returns the status, or 0 on a transport
  // failure (refused, reset, timed out, malformed), after which the connection is closed and the
  // request is not retried. A response saying `Connection: close` is honoured: the next call
  // reconnects.
  int exchange(const std::string& request);

  // Connections opened so far, the first one included.
  long connects() const { return connects_; }

 private:
  bool connect_now();
  void close_now();
  bool send_all(const std::string& bytes);
  // Reads until `buffer_` holds at least `size` bytes; false on EOF or error.
  bool fill(std::size_t size);
  // Reads one response; its status, or 0 when it is malformed or the connection failed.
  int read_response();
  bool read_chunked_body(std::size_t start);

  int port_;
  std::chrono::milliseconds timeout_;
  int fd_ = -1;
  long connects_ = 0;
  bool close_after_ = false;
  std::string buffer_;  // bytes read and not yet consumed
};

}  // namespace grasp::bench
