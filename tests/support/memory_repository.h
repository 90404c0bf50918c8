#pragma once

#include <map>
#include <string>

#include "affordance_repository.h"
#include "error.h"
#include "grasp_taxonomy.h"

namespace grasp::test {

// Just enough of AffordanceRepository for the recognition service: objects found by the
// name_key of their name or an alias. Writes are not the service's business.
class MemoryRepository : public AffordanceRepository {
 public:
  void add(ObjectAffordance object) {
    const std::string key = name_key(object.name);
    objects_[key] = std::move(object);
  }

  std::optional<ObjectAffordance> find(std::string_view name) const override {
    const std::string key = name_key(name);
    for (const auto& [object_key, object] : objects_) {
      if (object_key == key) return object;
      for (const auto& alias : object.aliases) {
        if (name_key(alias) == key) return object;
      }
    }
    return std::nullopt;
  }
  std::optional<NameMatch> find_name(std::string_view name) const override {
    ++find_name_calls_;
    const std::string key = name_key(name);
    for (const auto& [object_key, object] : objects_) {
      if (object_key == key) return NameMatch{object.name, object.name};
      for (const auto& alias : object.aliases) {
        if (name_key(alias) == key) return NameMatch{object.name, alias};
      }
    }
    return std::nullopt;
  }
  std::vector<ObjectAffordance> list() const override {
    ++list_calls_;
    std::vector<ObjectAffordance> out;
    for (const auto& [key, object] : objects_) out.push_back(object);
    return out;
  }
  std::int64_t revision() const override { return 0; }
  // How often list() ran: a resolution that reads every object is a full scan in SQLite.
  int list_calls() const { return list_calls_; }
  int find_name_calls() const { return find_name_calls_; }
  WriteResult apply(const ObjectChange&) override { throw unsupported(); }
  void apply_all(const std::vector<ObjectChange>&, bool) override { throw unsupported(); }
  void import_all(const std::vector<ObjectChange>&, const std::vector<TaskChange>&,
                  const ImportOptions&) override {
    throw unsupported();
  }
  void remove(std::string_view, const Precondition&) override { throw unsupported(); }
  TaskWriteResult apply_task(const TaskChange&) override { throw unsupported(); }
  void remove_task(std::string_view, std::string_view, const Precondition&) override {
    throw unsupported();
  }

 private:
  static Error unsupported() { return Error(ErrorCode::kInternal, "read-only test repository"); }
  std::map<std::string, ObjectAffordance> objects_;
  mutable int list_calls_ = 0;
  mutable int find_name_calls_ = 0;
};

}  // namespace grasp::test
