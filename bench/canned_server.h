#pragma once

#include <atomic>
#include <thread>

namespace grasp::bench {

// A server on 127.0.0.1 that answers every request with the same short 200, on keep-alive
// connections, from one epoll thread: what the load generator reaches against it is the most it
// can measure on this machine (http_load --self-test). Requests must have no body.
class CannedServer {
 public:
  CannedServer();  // listens on a free port; throws std::runtime_error when it cannot
  ~CannedServer();
  CannedServer(const CannedServer&) = delete;
  CannedServer& operator=(const CannedServer&) = delete;

  int port() const { return port_; }

 private:
  void serve();

  int listener_ = -1;
  int epoll_ = -1;
  int port_ = 0;
  std::atomic<bool> stopping_{false};
  std::thread thread_;
};

}  // namespace grasp::bench
