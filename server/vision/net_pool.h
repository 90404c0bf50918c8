#pragma once

#include <condition_variable>
#include <functional>
#include <mutex>
#include <opencv2/dnn.hpp>
#include <vector>

namespace grasp {

// A cv::dnn::Net is not thread-safe, so each concurrent request borrows one of `size` copies.
class NetPool {
 public:
  // Calls `load` once per copy.
  NetPool(std::size_t size, const std::function<cv::dnn::Net()>& load);

  class Lease {
   public:
    Lease(NetPool& pool, std::size_t index) : pool_(pool), index_(index) {}
    ~Lease() { pool_.give_back(index_); }
    Lease(const Lease&) = delete;
    Lease& operator=(const Lease&) = delete;
    cv::dnn::Net& net() { return pool_.nets_[index_]; }

   private:
    NetPool& pool_;
    std::size_t index_;
  };

  // Waits until a copy is free.
  Lease borrow();
  // Calls `run` on every copy in turn, e.g. a first forward pass, which allocates a network's
  // buffers: done at start-up, the first requests do not pay for it. Not while others borrow.
  void for_each(const std::function<void(cv::dnn::Net&)>& run);
  std::size_t size() const { return nets_.size(); }

 private:
  void give_back(std::size_t index);

  std::vector<cv::dnn::Net> nets_;
  std::vector<std::size_t> free_;
  std::mutex mutex_;
  std::condition_variable available_;
};

}  // namespace grasp
