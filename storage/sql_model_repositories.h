#pragma once

#include <memory>

#include "learned_head_repository.h"
#include "prior_repository.h"
#include "store_connection.h"

namespace grasp {

// Learned heads, each version kept, in the affordance database's file.
class SqlLearnedHeadRepository : public LearnedHeadRepository {
 public:
  explicit SqlLearnedHeadRepository(std::shared_ptr<StoreConnection> connection)
      : connection_(std::move(connection)) {}
  int save(const LearnedHead& head) override;
  std::optional<LearnedHead> latest(const std::string& base_model) const override;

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

}  // namespace grasp
