#pragma once

#include <memory>
#include <string>

#include "affordance_read_cache.h"
#include "affordance_repository.h"
#include "store_connection.h"

namespace grasp {

// The affordance database in SQLite: objects, aliases, counts and explicit distributions.
class SqlAffordanceRepository : public AffordanceRepository {
 public:
  using Options = StoreConnection::Options;

  explicit SqlAffordanceRepository(std::shared_ptr<StoreConnection> connection)
      : connection_(std::move(connection)) {}
  // Opens a connection of its own (tests, and the one-shot commands).
  SqlAffordanceRepository(const std::string& path, Options options)
      : connection_(std::make_shared<StoreConnection>(path, options)) {}
  explicit SqlAffordanceRepository(const std::string& path)
      : SqlAffordanceRepository(path, Options{}) {}

  std::optional<ObjectAffordance> find(std::string_view name) const override;
  std::optional<NameMatch> find_name(std::string_view name) const override;
  std::vector<ObjectAffordance> list() const override;
  std::int64_t revision() const override;
  WriteResult apply(const ObjectChange& change) override;
  void apply_all(const std::vector<ObjectChange>& changes, bool replace_all) override;
  void import_all(const std::vector<ObjectChange>& changes, const std::vector<TaskChange>& tasks,
                  const ImportOptions& options) override;
  void remove(std::string_view name, const Precondition& precondition) override;
  TaskWriteResult apply_task(const TaskChange& change) override;
  void remove_task(std::string_view object, std::string_view task,
                   const Precondition& precondition) override;

  static int schema_version() { return StoreConnection::schema_version(); }
  std::string integrity_check() const { return connection_->integrity_check(); }

 private:
  std::shared_ptr<StoreConnection> connection_;
  // find()'s answers until the database changes; used only under the connection's lock.
  mutable AffordanceReadCache cache_;
};

}  // namespace grasp
