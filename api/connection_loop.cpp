#include "connection_loop.h"

#include <arpa/inet.h>
#include <netdb.h>
#include <netinet/in.h>
#include <netinet/tcp.h>
#include <pthread.h>
#include <sys/epoll.h>
#include <sys/eventfd.h>
#include <sys/socket.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <condition_variable>
#include <cstring>
#include <deque>
#include <mutex>
#include <unordered_map>
#include <utility>
#include <vector>

#include "chunked_body.h"
#include "error.h"
#include "log.h"

namespace grasp::api {
namespace {

using Clock = std::chrono::steady_clock;

constexpr std::size_t kReadChunk = 64u << 10;
constexpr std::size_t kReadPerWakeup = 1u << 20;     // then other connections get their turn
constexpr std::size_t kMaxReadAhead = 1u << 20;      // pipelined bytes held while one request runs
constexpr std::size_t kMaxPendingOutput = 4u << 20;  // a handler waits while more is unsent
constexpr std::size_t kResumeOutput = 1u << 20;
// The HTTP library matches std::regex, which recurses once per character, against paths and part
// headers of up to 8 KiB: a few MiB of stack, several times that under AddressSanitizer.
constexpr std::size_t kWorkerStack = 64u << 20;
constexpr auto kSweepInterval = std::chrono::milliseconds(50);
constexpr auto kAcceptPause = std::chrono::milliseconds(100);
constexpr std::size_t kMaxLingerBytes = 4u << 20;  // read and dropped before a refusal's close

// Threads with large stacks (std::thread cannot set one) that run posted jobs in order.
class WorkerPool {
 public:
  explicit WorkerPool(std::size_t threads) {
    pthread_attr_t attributes;
    pthread_attr_init(&attributes);
    pthread_attr_setstacksize(&attributes, kWorkerStack);
    for (std::size_t i = 0; i < std::max<std::size_t>(1, threads); ++i) {
      pthread_t thread;
      if (pthread_create(&thread, &attributes, &WorkerPool::main, this) == 0) {
        threads_.push_back(thread);
      }
    }
    pthread_attr_destroy(&attributes);
    if (threads_.empty()) throw Error(ErrorCode::kInternal, "cannot start worker threads");
  }
  ~WorkerPool() { shutdown(); }

  void post(std::function<void()> job) {
    {
      std::lock_guard<std::mutex> lock(mutex_);
      jobs_.push_back(std::move(job));
    }
    ready_.notify_one();
  }

  // Jobs not yet started are dropped; running ones are waited for.
  void shutdown() {
    {
      std::lock_guard<std::mutex> lock(mutex_);
      if (stopping_) return;
      stopping_ = true;
      jobs_.clear();
    }
    ready_.notify_all();
    for (pthread_t thread : threads_) pthread_join(thread, nullptr);
  }

 private:
  static void* main(void* self) {
    auto& pool = *static_cast<WorkerPool*>(self);
    while (true) {
      std::function<void()> job;
      {
        std::unique_lock<std::mutex> lock(pool.mutex_);
        pool.ready_.wait(lock, [&pool] { return pool.stopping_ || !pool.jobs_.empty(); });
        if (pool.stopping_) return nullptr;
        job = std::move(pool.jobs_.front());
        pool.jobs_.pop_front();
      }
      job();
    }
  }

  std::mutex mutex_;
  std::condition_variable ready_;
  std::deque<std::function<void()>> jobs_;
  bool stopping_ = false;
  std::vector<pthread_t> threads_;
};

std::string address_text(const sockaddr_storage& address, int& port) {
  char text[INET6_ADDRSTRLEN] = "";
  if (address.ss_family == AF_INET) {
    const auto& v4 = reinterpret_cast<const sockaddr_in&>(address);
    inet_ntop(AF_INET, &v4.sin_addr, text, sizeof text);
    port = ntohs(v4.sin_port);
  } else if (address.ss_family == AF_INET6) {
    const auto& v6 = reinterpret_cast<const sockaddr_in6&>(address);
    inet_ntop(AF_INET6, &v6.sin6_addr, text, sizeof text);
    port = ntohs(v6.sin6_port);
  }
  return text;
}

Peer peer_of(int fd) {
  Peer peer;
  sockaddr_storage address{};
  socklen_t length = sizeof address;
  if (getpeername(fd, reinterpret_cast<sockaddr*>(&address), &length) == 0) {
    peer.remote_addr = address_text(address, peer.remote_port);
  }
  length = sizeof address;
  if (getsockname(fd, reinterpret_cast<sockaddr*>(&address), &length) == 0) {
    peer.local_addr = address_text(address, peer.local_port);
  }
  return peer;
}

// Sends what the socket takes now: the bytes sent, or -1 when the connection is broken.
ssize_t send_some(int fd, const char* data, std::size_t size) {
  std::size_t sent = 0;
  while (sent < size) {
    const ssize_t n = ::send(fd, data + sent, size - sent, MSG_NOSIGNAL | MSG_DONTWAIT);
    if (n > 0) {
      sent += static_cast<std::size_t>(n);
    } else if (n < 0 && errno == EINTR) {
      continue;
    } else if (n < 0 && (errno == EAGAIN || errno == EWOULDBLOCK)) {
      break;
    } else {
      return -1;
    }
  }
  return static_cast<ssize_t>(sent);
}

}  // namespace

struct ConnectionLoop::Connection {
  enum class Phase {
    kHead,     // waiting for (the rest of) a head
    kBody,     // reading the body of `head`
    kBusy,     // a worker is serving the request
    kClosing,  // sending the last response, then lingering
    kLinger,   // our side is shut; reading what the client still sends, then closing
  };

  int fd = -1;
  Peer peer;
  Phase phase = Phase::kHead;
  std::string in;  // received, not yet consumed from in_pos
  std::size_t in_pos = 0;
  bool head_started = false;  // a byte of the current request has arrived
  std::optional<RequestHead> head;
  std::string request;  // the normalized head, then the body as it arrives (Content-Length)
  std::optional<ChunkedBody> chunked;
  std::string chunked_data;  // the decoded chunked body so far
  std::uint64_t body_left = 0;
  std::size_t body_received = 0;
  std::size_t reserved = 0;  // bytes counted against the body budget
  std::size_t requests = 0;  // answered so far
  Clock::time_point phase_start;
  bool close_after = false;              // once the output is sent
  bool peer_done = false;                // the client shut its side
  std::atomic<bool> client_left{false};  // peer_done, as the worker answering it may read it
  bool hung_up = false;                  // the socket is gone both ways (or failed): out of epoll
  std::size_t dropped = 0;               // bytes read and dropped since the last answer was decided
  std::uint32_t interest = 0;

  // Shared with the worker answering on this connection.
  std::mutex mutex;
  std::condition_variable drained;
  std::string out;  // unsent from out_pos
  std::size_t out_pos = 0;
  bool dead = false;  // the socket is closed (or broken): writes fail
  Clock::time_point write_progress;

  std::size_t pending_output() const { return out.size() - out_pos; }
};

class ConnectionLoop::Impl {
 public:
  Impl(ConnectionLimits limits, std::size_t workers, RequestHandlers handlers)
      : limits_(limits), handlers_(std::move(handlers)), workers_(workers) {
    epoll_ = epoll_create1(EPOLL_CLOEXEC);
    wake_ = eventfd(0, EFD_NONBLOCK | EFD_CLOEXEC);
    if (epoll_ < 0 || wake_ < 0) {
      throw Error(ErrorCode::kInternal, std::string("cannot set up epoll: ") + strerror(errno));
    }
    add(wake_, EPOLLIN);
  }

  ~Impl() {
    if (listen_fd_ >= 0) ::close(listen_fd_);
    ::close(wake_);
    ::close(epoll_);
  }

  int bind(const std::string& host, int port) {
    addrinfo hints{};
    hints.ai_family = AF_UNSPEC;
    hints.ai_socktype = SOCK_STREAM;
    hints.ai_flags = AI_PASSIVE | AI_NUMERICSERV;
    addrinfo* found = nullptr;
    const std::string service = std::to_string(port);
    const std::string where = host + ":" + service;
    if (getaddrinfo(host.empty() ? nullptr : host.c_str(), service.c_str(), &hints, &found) != 0) {
      throw Error(ErrorCode::kUnavailable, "cannot listen on " + where + " (unknown address)");
    }
    int fd = -1;
    for (addrinfo* a = found; a && fd < 0; a = a->ai_next) {
      fd = ::socket(a->ai_family, a->ai_socktype | SOCK_NONBLOCK | SOCK_CLOEXEC, a->ai_protocol);
      if (fd < 0) continue;
      const int yes = 1;
      setsockopt(fd, SOL_SOCKET, SO_REUSEADDR, &yes, sizeof yes);
      if (::bind(fd, a->ai_addr, a->ai_addrlen) != 0 || ::listen(fd, SOMAXCONN) != 0) {
        ::close(fd);
        fd = -1;
      }
    }
    freeaddrinfo(found);
    if (fd < 0) {
      throw Error(ErrorCode::kUnavailable,
                  "cannot listen on " + where + " (in use, or not an address of this machine)");
    }
    sockaddr_storage address{};
    socklen_t length = sizeof address;
    getsockname(fd, reinterpret_cast<sockaddr*>(&address), &length);
    int bound_port = port;
    address_text(address, bound_port);
    listen_fd_ = fd;
    add(listen_fd_, EPOLLIN);
    return bound_port;
  }

  int listen_fd() const { return listen_fd_; }

  void run() {
    std::vector<epoll_event> events(256);
    auto next_sweep = Clock::now() + kSweepInterval;
    while (!stopping_) {
      const auto wait =
          std::chrono::duration_cast<std::chrono::milliseconds>(next_sweep - Clock::now());
      const int n = epoll_wait(epoll_, events.data(), static_cast<int>(events.size()),
                               static_cast<int>(std::max<std::int64_t>(0, wait.count())));
      for (int i = 0; i < n; ++i) {
        const int fd = events[static_cast<std::size_t>(i)].data.fd;
        const std::uint32_t what = events[static_cast<std::size_t>(i)].events;
        if (fd == wake_) {
          std::uint64_t count = 0;
          [[maybe_unused]] auto ignored = ::read(wake_, &count, sizeof count);
          handle_wakeups();
        } else if (fd == listen_fd_) {
          accept_all();
        } else if (auto it = connections_.find(fd); it != connections_.end()) {
          std::shared_ptr<Connection> c = it->second;
          if (what & EPOLLOUT) flush(c);
          if (what & (EPOLLIN | EPOLLHUP | EPOLLERR)) receive(c);
          if ((what & (EPOLLHUP | EPOLLERR)) && c->fd >= 0) hang_up(c);
        }
      }
      if (Clock::now() >= next_sweep) {
        sweep();
        next_sweep = Clock::now() + kSweepInterval;
      }
    }
    std::vector<std::shared_ptr<Connection>> all;
    for (auto& entry : connections_) all.push_back(entry.second);
    for (auto& c : all) close_now(c);
    workers_.shutdown();
  }

  void stop() {
    stopping_ = true;
    wake();
  }

  void abandon_busy() { abandon_busy_ = true; }

  void request_close_idle() {
    close_idle_requested_ = true;
    wake();
  }

  Stats stats() const {
    Stats out;
    out.open_connections = open_;
    out.accepted = accepted_;
    out.refused_connections = refused_;
    out.timed_out = timed_out_;
    return out;
  }

  // Called by a worker: bytes for `c`, sent now when the socket takes them, else queued.
  bool write(const std::shared_ptr<Connection>& c, std::string_view bytes) {
    std::unique_lock<std::mutex> lock(c->mutex);
    if (c->dead) return false;
    if (c->pending_output() == 0) {
      c->out.clear();
      c->out_pos = 0;
      const ssize_t sent = send_some(c->fd, bytes.data(), bytes.size());
      if (sent < 0) {
        c->dead = true;
        lock.unlock();
        notify(c);
        return false;
      }
      if (static_cast<std::size_t>(sent) == bytes.size()) return true;
      bytes.remove_prefix(static_cast<std::size_t>(sent));
      c->write_progress = Clock::now();
      c->out.append(bytes);
      lock.unlock();
      notify(c);  // the loop waits for the socket to take the rest
      return true;
    }
    c->out.append(bytes);
    while (c->pending_output() > kMaxPendingOutput && !c->dead) {
      const auto progress = c->write_progress;
      c->drained.wait_until(lock, progress + limits_.write_timeout);
      if (c->write_progress == progress && c->pending_output() > kMaxPendingOutput) {
        c->dead = true;  // the loop closes it at its next sweep
      }
    }
    return !c->dead;
  }

  void complete(const std::shared_ptr<Connection>& c, bool keep) {
    {
      std::lock_guard<std::mutex> lock(wake_mutex_);
      completions_.emplace_back(c, keep);
    }
    wake();
  }

 private:
  class Writer : public ResponseWriter {
   public:
    Writer(Impl& loop, std::shared_ptr<Connection> c) : loop_(loop), c_(std::move(c)) {}
    bool write(std::string_view bytes) override { return loop_.write(c_, bytes); }
    bool abandoned() const override {
      if (c_->client_left || loop_.abandon_busy_) return true;
      std::lock_guard<std::mutex> lock(c_->mutex);
      return c_->dead;
    }

   private:
    Impl& loop_;
    std::shared_ptr<Connection> c_;
  };

  void add(int fd, std::uint32_t events) {
    epoll_event event{};
    event.events = events;
    event.data.fd = fd;
    epoll_ctl(epoll_, EPOLL_CTL_ADD, fd, &event);
  }

  void wake() {
    const std::uint64_t one = 1;
    [[maybe_unused]] auto ignored = ::write(wake_, &one, sizeof one);
  }

  void notify(const std::shared_ptr<Connection>& c) {
    {
      std::lock_guard<std::mutex> lock(wake_mutex_);
      wakeups_.push_back(c);
    }
    wake();
  }

  void handle_wakeups() {
    std::vector<std::shared_ptr<Connection>> wakeups;
    std::vector<std::pair<std::shared_ptr<Connection>, bool>> completions;
    {
      std::lock_guard<std::mutex> lock(wake_mutex_);
      wakeups.swap(wakeups_);
      completions.swap(completions_);
    }
    for (auto& c : wakeups) {
      if (c->fd >= 0) flush(c);
    }
    for (auto& [c, keep] : completions) finish_request(c, keep);
    if (close_idle_requested_.exchange(false)) {
      std::vector<std::shared_ptr<Connection>> idle;
      for (auto& entry : connections_) {
        const auto phase = entry.second->phase;
        if (phase == Connection::Phase::kHead || phase == Connection::Phase::kBody) {
          idle.push_back(entry.second);
        }
      }
      for (auto& c : idle) close_now(c);
    }
  }

  void accept_all() {
    while (true) {
      const int fd = accept4(listen_fd_, nullptr, nullptr, SOCK_NONBLOCK | SOCK_CLOEXEC);
      if (fd < 0) {
        if (errno == EINTR || errno == ECONNABORTED) continue;
        if (errno == EMFILE || errno == ENFILE || errno == ENOBUFS || errno == ENOMEM) {
          // Out of descriptors: stop accepting for a moment rather than spin on the socket.
          epoll_ctl(epoll_, EPOLL_CTL_DEL, listen_fd_, nullptr);
          accept_paused_until_ = Clock::now() + kAcceptPause;
          if (!warned_descriptors_) {
            log_event(LogLevel::kWarning, "out of file descriptors; not accepting for a moment",
                      {{"open_connections", std::to_string(open_), true}});
            warned_descriptors_ = true;
          }
        }
        return;
      }
      if (connections_.size() >= limits_.max_connections && !evict_one()) {
        refuse_connection(fd);
        continue;
      }
      const int yes = 1;
      setsockopt(fd, IPPROTO_TCP, TCP_NODELAY, &yes, sizeof yes);
      auto c = std::make_shared<Connection>();
      c->fd = fd;
      c->peer = peer_of(fd);
      c->phase_start = Clock::now();
      c->interest = EPOLLIN;
      add(fd, EPOLLIN);
      connections_[fd] = c;
      ++accepted_;
      open_ = connections_.size();
    }
  }

  // Makes room for a new connection by closing the one that waits longest without a request in
  // progress: an idle one first, else the oldest that is still sending its head.
  bool evict_one() {
    std::shared_ptr<Connection> victim;
    bool victim_idle = false;
    for (auto& entry : connections_) {
      const auto& c = entry.second;
      if (c->phase != Connection::Phase::kHead) continue;
      const bool idle = !c->head_started;
      if (!victim || (idle && !victim_idle) ||
          (idle == victim_idle && c->phase_start < victim->phase_start)) {
        victim = c;
        victim_idle = idle;
      }
    }
    if (!victim) return false;
    close_now(victim);
    return true;
  }

  void refuse_connection(int fd) {
    ++refused_;
    const std::string answer =
        handlers_.render(Refusal{503, ErrorCode::kUnavailable,
                                 "the server has " + std::to_string(limits_.max_connections) +
                                     " connections open, each busy; retry shortly",
                                 1},
                         nullptr);
    send_some(fd, answer.data(), answer.size());
    ::close(fd);
  }

  // Whether to read more from the socket now: always while a request is arriving (each read is
  // consumed at once), up to kMaxReadAhead of pipelined bytes while one is answered.
  bool wants_input(const Connection& c) const {
    if (c.peer_done) return false;
    if (c.phase == Connection::Phase::kBusy) return c.in.size() - c.in_pos < kMaxReadAhead;
    return true;
  }

  void receive(const std::shared_ptr<Connection>& c) {
    std::size_t taken = 0;
    char buffer[kReadChunk];
    while (c->fd >= 0 && wants_input(*c) && taken < kReadPerWakeup) {
      ssize_t n;
      if (c->phase == Connection::Phase::kBody && c->head->framing == BodyFraming::kLength &&
          c->in_pos == c->in.size() && c->body_left > 0) {
        // The body goes straight to where the handler will read it.
        const std::size_t want =
            static_cast<std::size_t>(std::min<std::uint64_t>(c->body_left, 256u << 10));
        const std::size_t at = c->request.size();
        c->request.resize(at + want);
        n = ::recv(c->fd, c->request.data() + at, want, 0);
        c->request.resize(at + static_cast<std::size_t>(std::max<ssize_t>(0, n)));
        if (n > 0) {
          c->body_left -= static_cast<std::size_t>(n);
          c->body_received += static_cast<std::size_t>(n);
        }
      } else {
        n = ::recv(c->fd, buffer, sizeof buffer, 0);
        if (n > 0 &&
            (c->phase == Connection::Phase::kLinger || c->phase == Connection::Phase::kClosing)) {
          c->dropped += static_cast<std::size_t>(n);
          if (c->dropped > kMaxLingerBytes) {
            close_now(c);  // a flood after its answer: no more of it is read
            return;
          }
        } else if (n > 0) {
          c->in.append(buffer, static_cast<std::size_t>(n));
        }
      }
      if (n > 0) {
        taken += static_cast<std::size_t>(n);
        advance(c);
        continue;
      }
      if (n == 0) {
        c->peer_done = true;
        c->client_left = true;
        break;
      }
      if (errno == EINTR) continue;
      if (errno == EAGAIN || errno == EWOULDBLOCK) break;
      close_now(c);
      return;
    }
    if (c->fd < 0) return;
    if (c->fd >= 0 && c->peer_done) {
      switch (c->phase) {
        case Connection::Phase::kHead:
        case Connection::Phase::kBody:
          // Nothing more can arrive: what was answered goes out, an incomplete request does not.
          c->phase = Connection::Phase::kClosing;
          flush(c);
          return;
        case Connection::Phase::kLinger:
          close_now(c);
          return;
        case Connection::Phase::kBusy:  // answered (and what is pipelined behind it), then closed
        case Connection::Phase::kClosing:
          break;
      }
    }
    update_interest(c);
  }

  // The socket is gone both ways, or failed: level-triggered epoll would report it forever, so
  // it leaves epoll; a request in progress finishes into the void and the connection closes.
  void hang_up(const std::shared_ptr<Connection>& c) {
    if (c->phase != Connection::Phase::kBusy) {
      close_now(c);
      return;
    }
    c->hung_up = true;
    c->peer_done = true;
    c->client_left = true;
    epoll_ctl(epoll_, EPOLL_CTL_DEL, c->fd, nullptr);
  }

  // Moves the connection through as much of its buffered input as it can.
  void advance(const std::shared_ptr<Connection>& c) {
    while (c->fd >= 0) {
      if (c->phase == Connection::Phase::kHead) {
        if (!read_head(c)) break;
      } else if (c->phase == Connection::Phase::kBody) {
        read_body(c);
        break;
      } else {
        break;
      }
    }
    compact(*c);
  }

  // True when a head was read and the body phase begun; false to wait (or after a refusal).
  bool read_head(const std::shared_ptr<Connection>& c) {
    // Empty lines before a request line are skipped (RFC 9112 section 2.2).
    while (c->in_pos < c->in.size() && (c->in[c->in_pos] == '\r' || c->in[c->in_pos] == '\n')) {
      ++c->in_pos;
    }
    const std::string_view pending = std::string_view(c->in).substr(c->in_pos);
    if (pending.empty()) return false;
    if (!c->head_started) {
      c->head_started = true;
      c->phase_start = Clock::now();
    }
    const auto end = find_head_end(pending);
    if (!end) {
      if (pending.find('\n') == std::string_view::npos &&
          pending.size() > limits_.head.max_request_line) {
        refuse(c,
               Refusal{414, ErrorCode::kTooLarge,
                       "the request line is over " + std::to_string(limits_.head.max_request_line) +
                           " bytes; send long parameters in a body",
                       0},
               nullptr);
      } else if (pending.size() > limits_.head.max_head) {
        refuse(c,
               Refusal{431, ErrorCode::kTooLarge,
                       "the request's headers are over " + std::to_string(limits_.head.max_head) +
                           " bytes",
                       0},
               nullptr);
      }
      return false;
    }
    auto parsed = parse_request_head(pending.substr(0, *end), limits_.head);
    if (auto* refusal = std::get_if<Refusal>(&parsed)) {
      refuse(c, *refusal, nullptr);
      return false;
    }
    RequestHead head = std::move(std::get<RequestHead>(parsed));
    c->in_pos += *end;
    if (auto refusal = handlers_.check_head(head)) {
      refuse(c, *refusal, &head);
      return false;
    }
    if (head.framing == BodyFraming::kLength && head.content_length > limits_.max_body) {
      refuse(c, body_too_large(), &head);
      return false;
    }
    const std::size_t need =
        *end + (head.framing == BodyFraming::kLength ? head.content_length : 0);
    if (!reserve(*c, need)) {
      refuse(c, too_busy(), &head);
      return false;
    }
    c->body_received = 0;
    c->phase_start = Clock::now();
    c->phase = Connection::Phase::kBody;
    if (head.framing == BodyFraming::kLength) {
      c->request = normalized_head(head, static_cast<std::size_t>(head.content_length));
      c->request.reserve(c->request.size() + static_cast<std::size_t>(head.content_length));
      c->body_left = head.content_length;
    } else if (head.framing == BodyFraming::kChunked) {
      c->chunked.emplace(limits_.max_body);
      c->chunked_data.clear();
    } else {
      c->request = normalized_head(head, 0);
    }
    const bool interim =
        head.expect_continue && head.framing != BodyFraming::kNone && c->in_pos == c->in.size();
    c->head = std::move(head);
    if (interim) queue_output(c, "HTTP/1.1 100 Continue\r\n\r\n");
    return true;
  }

  void read_body(const std::shared_ptr<Connection>& c) {
    const RequestHead& head = *c->head;
    std::string_view pending = std::string_view(c->in).substr(c->in_pos);
    if (head.framing == BodyFraming::kLength) {
      const std::size_t take =
          static_cast<std::size_t>(std::min<std::uint64_t>(c->body_left, pending.size()));
      c->request.append(pending.data(), take);
      c->in_pos += take;
      c->body_left -= take;
      c->body_received += take;
      if (c->body_left == 0) dispatch(c);
      return;
    }
    if (head.framing == BodyFraming::kChunked) {
      const std::size_t before = c->chunked_data.size();
      c->in_pos += c->chunked->feed(pending, c->chunked_data);
      c->body_received = c->chunked_data.size();
      if (!reserve(*c, c->chunked_data.size() - before)) {
        refuse(c, too_busy(), c->head ? &*c->head : nullptr);
        return;
      }
      switch (c->chunked->state()) {
        case ChunkedBody::State::kMore:
          return;
        case ChunkedBody::State::kMalformed:
          refuse(c, Refusal{400, ErrorCode::kInvalidInput, c->chunked->problem(), 0}, &head);
          return;
        case ChunkedBody::State::kTooLarge:
          refuse(c, body_too_large(), &head);
          return;
        case ChunkedBody::State::kDone:
          c->request = normalized_head(head, c->chunked_data.size());
          c->request += c->chunked_data;
          std::string().swap(c->chunked_data);
          c->chunked.reset();
          dispatch(c);
          return;
      }
    }
    dispatch(c);
  }

  Refusal body_too_large() const {
    return Refusal{413, ErrorCode::kTooLarge,
                   "the request body is over " + std::to_string(limits_.max_body >> 20) +
                       " MiB; raise it with --max-body-mb",
                   0};
  }

  Refusal too_busy() const {
    return Refusal{503, ErrorCode::kUnavailable,
                   "the server is receiving too many request bodies at once; retry shortly", 1};
  }

  bool reserve(Connection& c, std::size_t bytes) {
    if (budget_used_ + bytes > limits_.body_budget) return false;
    budget_used_ += bytes;
    c.reserved += bytes;
    return true;
  }

  void release(Connection& c) {
    budget_used_ -= c.reserved;
    c.reserved = 0;
  }

  void dispatch(const std::shared_ptr<Connection>& c) {
    c->phase = Connection::Phase::kBusy;
    const bool last =
        c->requests + 1 >= limits_.max_requests_per_connection || stopping_ || !c->head->keep_alive;
    auto head = std::make_shared<RequestHead>(std::move(*c->head));
    c->head.reset();
    auto request = std::make_shared<std::string>(std::move(c->request));
    c->request.clear();
    workers_.post([this, c, head, request, last]() mutable {
      Writer writer(*this, c);
      bool keep = false;
      try {
        keep = handlers_.serve(*head, std::move(*request), c->peer, last, writer);
      } catch (const std::exception& e) {
        log_event(LogLevel::kError, std::string("a request's handling failed: ") + e.what());
      }
      complete(c, keep && !last);
    });
  }

  void finish_request(const std::shared_ptr<Connection>& c, bool keep) {
    release(*c);
    if (c->fd < 0) return;
    if (c->hung_up) {
      close_now(c);
      return;
    }
    ++c->requests;
    c->head_started = false;
    c->phase_start = Clock::now();
    if (!keep || stopping_) {
      c->phase = Connection::Phase::kClosing;
      flush(c);
      return;
    }
    c->phase = Connection::Phase::kHead;
    advance(c);  // requests pipelined behind it
    if (c->fd < 0) return;
    if (c->peer_done && c->phase != Connection::Phase::kBusy) {
      c->phase = Connection::Phase::kClosing;
      flush(c);
      return;
    }
    update_interest(c);
  }

  // Answers `refusal` and closes the connection once the answer is out.
  // `head` may be the connection's own, so the answer is rendered before that is reset.
  void refuse(const std::shared_ptr<Connection>& c, const Refusal& refusal,
              const RequestHead* head) {
    Refusal shaped = refusal;
    if (!head) {
      const std::string_view pending = std::string_view(c->in).substr(c->in_pos);
      shaped.oip_path = names_oip_path(pending);
      shaped.head_method = pending.substr(0, 5) == "HEAD ";
    }
    const std::string answer = handlers_.render(shaped, head);
    release(*c);
    c->head.reset();
    c->chunked.reset();
    std::string().swap(c->request);
    std::string().swap(c->chunked_data);
    c->in.clear();
    c->in_pos = 0;
    c->phase = Connection::Phase::kClosing;
    queue_output(c, answer);
  }

  void queue_output(const std::shared_ptr<Connection>& c, const std::string& bytes) {
    {
      std::lock_guard<std::mutex> lock(c->mutex);
      if (c->dead) return;
      if (c->pending_output() == 0) {
        c->out.clear();
        c->out_pos = 0;
        c->write_progress = Clock::now();
      }
      c->out += bytes;
    }
    flush(c);
  }

  // Sends what is pending; on the last response's end, starts closing.
  void flush(const std::shared_ptr<Connection>& c) {
    bool broken = false;
    bool empty = false;
    {
      std::lock_guard<std::mutex> lock(c->mutex);
      if (c->dead) {
        broken = true;
      } else if (c->pending_output() > 0) {
        const ssize_t sent = send_some(c->fd, c->out.data() + c->out_pos, c->pending_output());
        if (sent < 0) {
          broken = true;
        } else if (sent > 0) {
          c->out_pos += static_cast<std::size_t>(sent);
          c->write_progress = Clock::now();
          if (c->pending_output() <= kResumeOutput) c->drained.notify_all();
        }
      }
      empty = !broken && c->pending_output() == 0;
      if (empty) {
        c->out.clear();
        c->out_pos = 0;
      }
    }
    if (broken) {
      close_now(c);
      return;
    }
    if (empty && c->phase == Connection::Phase::kClosing) {
      linger(c);
      return;
    }
    update_interest(c);
  }

  // Our side is done: shut it and read what the client still sends for a moment, so that the
  // kernel does not reset the connection (and destroy our answer) over bytes left unread.
  void linger(const std::shared_ptr<Connection>& c) {
    if (c->peer_done) {
      close_now(c);
      return;
    }
    ::shutdown(c->fd, SHUT_WR);
    c->phase = Connection::Phase::kLinger;
    c->phase_start = Clock::now();
    c->in.clear();
    c->in_pos = 0;
    update_interest(c);
  }

  void update_interest(const std::shared_ptr<Connection>& c) {
    if (c->fd < 0 || c->hung_up) return;
    std::uint32_t want = wants_input(*c) ? static_cast<std::uint32_t>(EPOLLIN) : 0u;
    {
      std::lock_guard<std::mutex> lock(c->mutex);
      if (c->pending_output() > 0) want |= EPOLLOUT;
    }
    if (want == c->interest) return;
    epoll_event event{};
    event.events = want;
    event.data.fd = c->fd;
    epoll_ctl(epoll_, EPOLL_CTL_MOD, c->fd, &event);
    c->interest = want;
  }

  void close_now(const std::shared_ptr<Connection>& c) {
    if (c->fd < 0) return;
    release(*c);
    connections_.erase(c->fd);
    if (!c->hung_up) epoll_ctl(epoll_, EPOLL_CTL_DEL, c->fd, nullptr);
    {
      std::lock_guard<std::mutex> lock(c->mutex);
      c->dead = true;
      ::close(c->fd);
      c->fd = -1;
      std::string().swap(c->out);
      c->out_pos = 0;
    }
    c->drained.notify_all();
    std::string().swap(c->in);
    c->in_pos = 0;
    open_ = connections_.size();
  }

  void compact(Connection& c) {
    if (c.in_pos == c.in.size()) {
      c.in.clear();
      c.in_pos = 0;
    } else if (c.in_pos > (64u << 10) && c.in_pos > c.in.size() / 2) {
      c.in.erase(0, c.in_pos);
      c.in_pos = 0;
    }
  }

  // Closes what waited too long: silently when no request was begun, with 408 otherwise.
  void sweep() {
    const auto now = Clock::now();
    if (accept_paused_until_ && now >= *accept_paused_until_) {
      accept_paused_until_.reset();
      add(listen_fd_, EPOLLIN);
    }
    std::vector<std::shared_ptr<Connection>> expired;
    std::vector<std::shared_ptr<Connection>> slow;
    for (auto& entry : connections_) {
      const auto& c = entry.second;
      switch (c->phase) {
        case Connection::Phase::kHead:
          if (!c->head_started) {
            const auto limit = c->requests == 0 ? limits_.header_timeout : limits_.idle_timeout;
            if (now - c->phase_start > limit) expired.push_back(c);
          } else if (now - c->phase_start > limits_.header_timeout) {
            slow.push_back(c);
          }
          break;
        case Connection::Phase::kBody: {
          const auto allowed =
              limits_.body_grace +
              std::chrono::milliseconds(c->body_received * 1000 / limits_.min_body_rate);
          if (now - c->phase_start > allowed) slow.push_back(c);
          break;
        }
        case Connection::Phase::kBusy:
        case Connection::Phase::kClosing: {
          std::lock_guard<std::mutex> lock(c->mutex);
          if (c->dead ||
              (c->pending_output() > 0 && now - c->write_progress > limits_.write_timeout)) {
            expired.push_back(c);
          }
          break;
        }
        case Connection::Phase::kLinger:
          if (now - c->phase_start > limits_.linger) expired.push_back(c);
          break;
      }
    }
    for (auto& c : expired) {
      if (c->phase == Connection::Phase::kBusy || c->phase == Connection::Phase::kClosing) {
        ++timed_out_;
      }
      close_now(c);
    }
    for (auto& c : slow) {
      ++timed_out_;
      const bool body = c->phase == Connection::Phase::kBody;
      RequestHead head;
      if (body) head = *c->head;
      refuse(c,
             Refusal{408, ErrorCode::kTimeout,
                     body ? "the request body did not arrive in time"
                          : "the request's headers did not arrive within " +
                                std::to_string(limits_.header_timeout.count() / 1000) + " s",
                     0},
             body ? &head : nullptr);
    }
  }

  ConnectionLimits limits_;
  RequestHandlers handlers_;
  WorkerPool workers_;
  int epoll_ = -1;
  int wake_ = -1;
  int listen_fd_ = -1;
  std::atomic<bool> stopping_{false};
  std::atomic<bool> close_idle_requested_{false};
  std::atomic<bool> abandon_busy_{false};  // every request in progress reads as abandoned
  std::unordered_map<int, std::shared_ptr<Connection>> connections_;
  std::optional<Clock::time_point> accept_paused_until_;
  bool warned_descriptors_ = false;
  std::size_t budget_used_ = 0;
  std::atomic<std::size_t> open_{0};
  std::atomic<std::uint64_t> accepted_{0};
  std::atomic<std::uint64_t> refused_{0};
  std::atomic<std::uint64_t> timed_out_{0};

  std::mutex wake_mutex_;
  std::vector<std::shared_ptr<Connection>> wakeups_;
  std::vector<std::pair<std::shared_ptr<Connection>, bool>> completions_;
};

ConnectionLoop::ConnectionLoop(ConnectionLimits limits, std::size_t workers,
                               RequestHandlers handlers)
    : impl_(std::make_unique<Impl>(limits, workers, std::move(handlers))) {}

ConnectionLoop::~ConnectionLoop() = default;

int ConnectionLoop::bind(const std::string& host, int port) {
  const int bound = impl_->bind(host, port);
  listen_fd_ = impl_->listen_fd();
  return bound;
}

void ConnectionLoop::run() {
  running_ = true;
  impl_->run();
  running_ = false;
}

void ConnectionLoop::stop() { impl_->stop(); }

void ConnectionLoop::close_idle() { impl_->request_close_idle(); }

void ConnectionLoop::abandon_busy() { impl_->abandon_busy(); }

ConnectionLoop::Stats ConnectionLoop::stats() const { return impl_->stats(); }

}  // namespace grasp::api
