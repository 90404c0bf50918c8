#pragma once

#include <map>
#include <optional>
#include <set>
#include <string>
#include <vector>

#include "learned_head_repository.h"
#include "prior_repository.h"

namespace grasp::test {

// p(g) overrides in memory.
class MemoryPriors : public PriorRepository {
 public:
  std::optional<GraspDistribution> find(const std::string& model) const override {
    auto it = priors.find(model);
    if (it == priors.end()) return std::nullopt;
    return it->second;
  }
  std::map<std::string, GraspDistribution> all() const override { return priors; }
  void put(const std::string& model, const GraspDistribution& prior) override {
    priors[model] = prior;
  }
  bool remove(const std::string& model) override { return priors.erase(model) > 0; }

  std::map<std::string, GraspDistribution> priors;
};

// Learned heads in memory, versions from 1.
class MemoryHeads : public LearnedHeadRepository {
 public:
  int save(const LearnedHead& head) override {
    heads.push_back(head);
    heads.back().version = static_cast<int>(heads.size());
    return heads.back().version;
  }
  std::optional<LearnedHead> latest(const std::string& base_model,
                                    std::size_t dimensions) const override {
    for (auto it = heads.rbegin(); it != heads.rend(); ++it) {
      if (it->base_model == base_model && retired.count(it->version) == 0 &&
          (dimensions == 0 || it->model.dimensions == dimensions)) {
        return *it;
      }
    }
    return std::nullopt;
  }
  bool retire(int version) override {
    return version >= 1 && static_cast<std::size_t>(version) <= heads.size() &&
           retired.insert(version).second;
  }

  std::vector<LearnedHead> heads;
  std::set<int> retired;
};

}  // namespace grasp::test
