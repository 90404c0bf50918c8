#pragma once

#include <atomic>
#include <chrono>
#include <cstddef>
#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <string_view>

#include "request_head.h"

namespace grasp::api {

// How long and how much a client may take. Every wait is bounded: a client that sends slowly,
// or not at all, loses its connection and no one else waits for it.
struct ConnectionLimits {
  std::size_t max_connections = 1024;  // past it the longest-idle connection is closed, or 503
  std::chrono::milliseconds idle_timeout{15000};    // a keep-alive connection between requests
  std::chrono::milliseconds header_timeout{10000};  // a request's first byte to its blank line
  // A body may take body_grace plus one second for every min_body_rate bytes it has sent.
  std::chrono::milliseconds body_grace{10000};
  std::size_t min_body_rate = 16 << 10;            // bytes a second
  std::chrono::milliseconds write_timeout{30000};  // a response the client does not read
  std::chrono::milliseconds linger{2000};          // reading what a refused client still sends
  std::size_t max_body = 32u << 20;
  std::size_t body_budget = 256u << 20;  // request bytes held at once over all connections
  std::size_t max_requests_per_connection = 10000;
  HeadLimits head;
};

// The two ends of a connection, as the handlers' Request reports them.
struct Peer {
  std::string remote_addr;
  int remote_port = 0;
  std::string local_addr;
  int local_port = 0;
};

// Where a handler writes its response: bytes reach the client in order, as they are written.
class ResponseWriter {
 public:
  virtual ~ResponseWriter() = default;
  // False once the client is gone, or has not read for the write timeout; then stop writing.
  virtual bool write(std::string_view bytes) = 0;
  // True once the client closed its side or the socket failed, or the loop was told to abandon
  // every request in progress (a drain past its deadline): long work for it may stop. Any thread.
  virtual bool abandoned() const { return false; }
};

// What the loop asks of the server. check_head runs on the loop's thread and must not block;
// serve runs on a worker thread, render on either.
struct RequestHandlers {
  // Before any byte of the body is read: a refusal now (a missing key, an unknown route that
  // takes no body, ...), or nullopt to read the body.
  std::function<std::optional<Refusal>(const RequestHead&)> check_head;
  // A whole request: `request` is the normalized head and the body. Writes the response; returns
  // whether the connection may carry another request. `last`: it may not, whatever is answered.
  std::function<bool(const RequestHead& head, std::string request, const Peer& peer, bool last,
                     ResponseWriter& out)>
      serve;
  // A refusal as a complete response that closes the connection (`head` is null when the head
  // could not be read).
  std::function<std::string(const Refusal& refusal, const RequestHead* head)> render;
};

// Accepts connections on one socket, reads each request whole (head, then body) within the
// limits, and hands complete requests to a pool of worker threads; answers them in order on
// their connection (pipelined requests included) and closes a connection whenever its framing
// could be misread. One thread waits on all connections, so idle and slow clients hold no
// worker; a worker holds a request only once all of it has arrived.
class ConnectionLoop {
 public:
  ConnectionLoop(ConnectionLimits limits, std::size_t workers, RequestHandlers handlers);
  ~ConnectionLoop();
  ConnectionLoop(const ConnectionLoop&) = delete;
  ConnectionLoop& operator=(const ConnectionLoop&) = delete;

  // Listens on host:port (0: a free port) and returns the port; unavailable when it cannot.
  int bind(const std::string& host, int port);
  // Serves until stop(); then closes every connection and waits for the workers' requests.
  void run();
  // From any thread, before or during run().
  void stop();
  bool running() const { return running_; }
  // The listening socket while bound; -1 otherwise.
  int listening_socket() const { return listen_fd_; }

  // Closes every connection that has no request in progress (for a drain).
  void close_idle();
  // From now on every request in progress reads as abandoned (ResponseWriter::abandoned).
  void abandon_busy();

  struct Stats {
    std::size_t open_connections = 0;
    std::uint64_t accepted = 0;
    std::uint64_t refused_connections = 0;  // over max_connections with none idle
    std::uint64_t timed_out = 0;            // headers, body or response too slow
  };
  Stats stats() const;

 private:
  struct Connection;
  class Impl;
  std::unique_ptr<Impl> impl_;
  std::atomic<bool> running_{false};
  std::atomic<int> listen_fd_{-1};
};

}  // namespace grasp::api
