#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <string_view>

#include "affordance_repository.h"
#include "sql.h"

// Row-level operations on the affordance tables, shared by the repositories of one database.
// Each runs inside the caller's transaction and connection lock.
namespace grasp::affordance_rows {

// The object whose name or alias folds to `key`.
std::optional<std::int64_t> owner_of(sql::Database& db, const std::string& key);
// The object with a name or alias that folds to name_key(name), its name, and the alias that
// matched (nullopt when the name did); one indexed lookup.
struct KeyOwner {
  std::int64_t id = 0;
  std::string name;
  std::optional<std::string> alias;
};
std::optional<KeyOwner> key_owner(sql::Database& db, std::string_view name);
// key_owner's query, its one parameter the key (its plan is tested to search, never scan).
extern const char kKeyOwnerSql[];
// The object a write of `name` changes: nullopt when no name or alias folds to its key; conflict,
// naming the object, when one does but `match` does not allow it (an alias, another spelling).
std::optional<std::int64_t> written_object(sql::Database& db, const std::string& name,
                                           WriteMatch match);
ObjectAffordance load(sql::Database& db, std::int64_t id);
std::int64_t current_revision(sql::Database& db);
std::int64_t bump_revision(sql::Database& db);
// precondition_failed when it does not hold for the object `id` (nullopt: missing).
void check_precondition(sql::Database& db, const Precondition& precondition,
                        const std::optional<std::int64_t>& id, const std::string& name);
// Applies one change, stamping the object with `revision`. Counts set by the change replace the
// labels' (their annotations are no longer counted); a new object takes up the annotations left
// without an object that name it; conflict when the object would be left with no affordance.
WriteResult apply_change(sql::Database& db, const ObjectChange& change, std::int64_t revision);
// The names, as written, of the annotations linked to no object whose name has the key `key`
// (a training label's object, or one deleted since): what an object of that name takes up when
// made, and what a filter by that name finds while there is none.
std::vector<std::string> unlinked_names(sql::Database& db, const std::string& key);
// Adds `delta` (may be negative) to a count; a count that reaches zero is removed.
void add_count(sql::Database& db, std::int64_t object_id, const std::string& grasp, double delta);
// The task of the object `object_id` with the key of `task`; nullopt when it has none; when
// `exact`, conflict when its stored name is another spelling (`object` names the object in the
// message).
std::optional<std::int64_t> written_task(sql::Database& db, std::int64_t object_id,
                                         const std::string& object, const std::string& task,
                                         bool exact = true);
// Applies one task change, stamping the task and its object with `revision`. Counts set by the
// change replace the labels' (their annotations are no longer counted in the task); conflict when
// the task would be left with no affordance.
TaskWriteResult apply_task_change(sql::Database& db, const TaskChange& change,
                                  std::int64_t revision);
// Deletes the task, stamping its object with `revision` (its annotations are no longer counted in
// a task); not_found, conflict and
// precondition_failed as the repository's remove_task says.
void remove_task(sql::Database& db, const std::string& object, const std::string& task,
                 const Precondition& precondition, std::int64_t revision);
// As add_count, for the object's task keyed as `task`; nothing when it has no such task (or
// `task` is empty).
void add_task_count(sql::Database& db, std::int64_t object_id, const std::string& task,
                    const std::string& grasp, double delta);
// After a label's count is taken out: deletes the task keyed as `task` if it has neither counts
// nor a distribution left, then the object if it has neither. True when the object went.
bool drop_if_empty(sql::Database& db, std::int64_t object_id, const std::string& task);
// Marks the object as written at `revision`.
void touch(sql::Database& db, std::int64_t object_id, std::int64_t revision);

}  // namespace grasp::affordance_rows
