#include "net_pool.h"

namespace grasp {

NetPool::NetPool(std::size_t size, const std::function<cv::dnn::Net()>& load) {
  for (std::size_t i = 0; i < size; ++i) {
    nets_.push_back(load());
    free_.push_back(i);
  }
}

NetPool::Lease NetPool::borrow() {
  std::unique_lock<std::mutex> lock(mutex_);
  available_.wait(lock, [this] { return !free_.empty(); });
  const std::size_t index = free_.back();
  free_.pop_back();
  return Lease(*this, index);
}

void NetPool::for_each(const std::function<void(cv::dnn::Net&)>& run) {
  std::lock_guard<std::mutex> lock(mutex_);
  for (cv::dnn::Net& net : nets_) run(net);
}

void NetPool::give_back(std::size_t index) {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    free_.push_back(index);
  }
  available_.notify_one();
}

}  // namespace grasp
