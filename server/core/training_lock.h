#pragma once

namespace grasp {

// Held while a training job runs, so that one job runs at a time across every server that shares
// the store (the replicas of one PostgreSQL database).
class TrainingLock {
 public:
  virtual ~TrainingLock() = default;
  // False when another server holds it.
  virtual bool try_acquire() = 0;
  virtual void release() noexcept = 0;
};

}  // namespace grasp
