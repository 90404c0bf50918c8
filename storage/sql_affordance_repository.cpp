#include "sql_affordance_repository.h"

#include <set>

#include "affordance_rows.h"
#include "error.h"
#include "grasp_taxonomy.h"

namespace grasp {

using sql::Database;
using sql::Statement;
namespace rows = affordance_rows;

std::optional<ObjectAffordance> SqlAffordanceRepository::find(std::string_view name) const {
  const std::string key = name_key(name);
  if (key.empty()) return std::nullopt;
  return connection_->with([&](Database& db) -> std::optional<ObjectAffordance> {
    if (const auto* cached = cache_.find(db, key)) return *cached;
    const auto id = rows::owner_of(db, key);
    std::optional<ObjectAffordance> object;
    if (id) object = rows::load(db, *id);
    cache_.store(key, object);
    return object;
  });
}

std::optional<NameMatch> SqlAffordanceRepository::find_name(std::string_view name) const {
  return connection_->with([&](Database& db) -> std::optional<NameMatch> {
    auto owner = rows::key_owner(db, name);
    if (!owner) return std::nullopt;
    std::string matched = owner->alias.value_or(owner->name);
    return NameMatch{std::move(owner->name), std::move(matched)};
  });
}

std::vector<ObjectAffordance> SqlAffordanceRepository::list() const {
  return connection_->with([](Database& db) {
    std::vector<ObjectAffordance> objects;
    Statement statement(db, "SELECT id FROM objects ORDER BY key");
    while (statement.step()) objects.push_back(rows::load(db, statement.column_int(0)));
    return objects;
  });
}

std::int64_t SqlAffordanceRepository::revision() const {
  return connection_->with([](Database& db) { return rows::current_revision(db); });
}

WriteResult SqlAffordanceRepository::apply(const ObjectChange& change) {
  return connection_->with([&](Database& db) {
    sql::Transaction transaction(db);
    WriteResult result = rows::apply_change(db, change, rows::bump_revision(db));
    transaction.commit();
    return result;
  });
}

void SqlAffordanceRepository::apply_all(const std::vector<ObjectChange>& changes,
                                        bool replace_all) {
  import_all(changes, {}, replace_all);
}

void SqlAffordanceRepository::import_all(const std::vector<ObjectChange>& changes,
                                         const std::vector<TaskChange>& tasks, bool replace_all) {
  connection_->with([&](Database& db) {
    sql::Transaction transaction(db);
    const std::int64_t revision = rows::bump_revision(db);
    std::set<std::int64_t> touched;
    for (const auto& change : changes) {
      const std::string name = rows::apply_change(db, change, revision).object.name;
      const std::int64_t id = *rows::owner_of(db, name_key(name));
      if (!touched.insert(id).second) {
        throw Error(ErrorCode::kConflict, "'" + change.name +
                                              "' names the same object as an earlier column (" +
                                              name + "): nothing was imported");
      }
    }
    std::set<std::int64_t> touched_tasks;
    for (const auto& task : tasks) {
      const TaskWriteResult written = rows::apply_task_change(db, task, revision);
      const std::int64_t object_id = *rows::owner_of(db, name_key(written.object.name));
      touched.insert(object_id);
      const std::int64_t task_id =
          *rows::written_task(db, object_id, written.object.name, written.task.name);
      if (!touched_tasks.insert(task_id).second) {
        throw Error(ErrorCode::kConflict, "'" + task.object + "' with task '" + task.task +
                                              "' names the same task as an earlier column (" +
                                              written.object.name + ", " + written.task.name +
                                              "): nothing was imported");
      }
    }
    if (replace_all) {
      Statement all_tasks(db, "SELECT id FROM tasks");
      std::vector<std::int64_t> stale_tasks;
      while (all_tasks.step()) {
        if (touched_tasks.count(all_tasks.column_int(0)) == 0) {
          stale_tasks.push_back(all_tasks.column_int(0));
        }
      }
      for (std::int64_t id : stale_tasks) {
        Statement(db, "DELETE FROM tasks WHERE id = ?1").bind(1, id).run();
      }
      Statement all(db, "SELECT id FROM objects");
      std::vector<std::int64_t> stale;
      while (all.step()) {
        if (touched.count(all.column_int(0)) == 0) stale.push_back(all.column_int(0));
      }
      for (std::int64_t id : stale) {
        Statement(db, "DELETE FROM objects WHERE id = ?1").bind(1, id).run();
      }
    }
    transaction.commit();
  });
}

void SqlAffordanceRepository::remove(std::string_view name, const Precondition& precondition) {
  connection_->with([&](Database& db) {
    sql::Transaction transaction(db);
    const std::string text(name);
    auto id = rows::written_object(db, text, WriteMatch::kExactName);
    rows::check_precondition(db, precondition, id, text);
    if (!id) throw Error(ErrorCode::kNotFound, "no object or alias named '" + text + "'");
    rows::bump_revision(db);
    Statement(db, "DELETE FROM objects WHERE id = ?1").bind(1, *id).run();
    transaction.commit();
  });
}

TaskWriteResult SqlAffordanceRepository::apply_task(const TaskChange& change) {
  return connection_->with([&](Database& db) {
    sql::Transaction transaction(db);
    TaskWriteResult result = rows::apply_task_change(db, change, rows::bump_revision(db));
    transaction.commit();
    return result;
  });
}

void SqlAffordanceRepository::remove_task(std::string_view object, std::string_view task,
                                          const Precondition& precondition) {
  connection_->with([&](Database& db) {
    sql::Transaction transaction(db);
    rows::remove_task(db, std::string(object), std::string(task), precondition,
                      rows::bump_revision(db));
    transaction.commit();
  });
}

}  // namespace grasp
