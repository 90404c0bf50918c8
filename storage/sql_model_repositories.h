#pragma once

#include <memory>

#include "learned_head_repository.h"
#include "prior_repository.h"
#include "store_connection.h"
#include "training_lock.h"

namespace grasp {

// Learned heads, each version kept, in the affordance database's file.
class SqlLearnedHeadRepository : public LearnedHeadRepository {
 public:
  explicit SqlLearnedHeadRepository(std::shared_ptr<StoreConnection> connection)
      : connection_(std::move(connection)) {}
  int save(const LearnedHead& head) override;
  std::optional<LearnedHead> latest(const std::string& base_model,
                                    std::size_t dimensions) const override;
  bool retire(int version) override;

 private:
  std::shared_ptr<StoreConnection> connection_;
};

// Per-model p(g) overrides.
class SqlPriorRepository : public PriorRepository {
 public:
  explicit SqlPriorRepository(std::shared_ptr<StoreConnection> connection)
      : connection_(std::move(connection)) {}
  std::optional<GraspDistribution> find(const std::string& model) const override;
  std::map<std::string, GraspDistribution> all() const override;
  void put(const std::string& model, const GraspDistribution& prior) override;
  bool remove(const std::string& model) override;

 private:
  std::shared_ptr<StoreConnection> connection_;
};

// One training at a time across the servers of one database: a PostgreSQL session lock, which a
// server that dies lets go of; on an SQLite file, which one server serves, always granted.
class SqlTrainingLock : public TrainingLock {
 public:
  explicit SqlTrainingLock(std::shared_ptr<StoreConnection> connection)
      : connection_(std::move(connection)) {}
  bool try_acquire() override;
  void release() noexcept override;

 private:
  std::shared_ptr<StoreConnection> connection_;
};

// What other servers sharing the database changed in a table (0 on SQLite): a counter that moves.
std::int64_t others_changes_of(StoreConnection& connection, std::string_view table);

}  // namespace grasp
