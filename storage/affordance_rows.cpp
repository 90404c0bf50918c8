#include "affordance_rows.h"

#include <vector>

#include "error.h"
#include "grasp_taxonomy.h"

namespace grasp::affordance_rows {
namespace {

using sql::Database;
using sql::Statement;

GraspDistribution load_values(Database& db, const char* sql, std::int64_t id) {
  GraspDistribution values;
  Statement statement(db, sql);
  statement.bind(1, id);
  while (statement.step()) values[statement.column_text(0)] = statement.column_double(1);
  return values;
}

void claim_key(Database& db, const std::string& key, std::int64_t id, const std::string& what) {
  auto owner = owner_of(db, key);
  if (owner && *owner != id) {
    throw Error(ErrorCode::kConflict,
                "'" + what + "' already names another object (" + load(db, *owner).name + ")");
  }
}

void replace_values(Database& db, const char* table, const char* column, std::int64_t id,
                    const GraspDistribution& values, const char* owner = "object_id") {
  Statement(db, std::string("DELETE FROM ") + table + " WHERE " + owner + " = ?1")
      .bind(1, id)
      .run();
  Statement insert(db, std::string("INSERT INTO ") + table + " (" + owner + ", grasp, " + column +
                           ") VALUES (?1, ?2, ?3)");
  for (const auto& [grasp, value] : values) {
    if (!(value > 0.0)) continue;
    insert.bind(1, id).bind(2, grasp).bind(3, value).run();
    insert.reset();
  }
}

// precondition_failed, naming `what`, when `precondition` does not hold for the row `id` of
// `table` (objects or tasks; nullopt: missing). The revision is read alone, not with the row's
// aliases, counts and tasks.
void check_row_precondition(Database& db, const Precondition& precondition,
                            const std::optional<std::int64_t>& id, const char* table,
                            const std::string& what) {
  using Kind = Precondition::Kind;
  const auto fail = [&](const std::string& why) {
    throw Error(ErrorCode::kPreconditionFailed, what + " " + why);
  };
  switch (precondition.kind) {
    case Kind::kNone:
      return;
    case Kind::kExists:
      if (!id) fail("does not exist (If-Match)");
      return;
    case Kind::kAbsent:
      if (id) fail("already exists (If-None-Match)");
      return;
    case Kind::kRevision: {
      if (!id) fail("does not exist (If-Match)");
      Statement row(db, std::string("SELECT revision FROM ") + table + " WHERE id = ?1");
      row.bind(1, *id);
      if (!row.step()) fail("does not exist (If-Match)");
      if (const std::int64_t now = row.column_int(0); now != precondition.revision) {
        fail("is at revision " + std::to_string(now) + ", not " +
             std::to_string(precondition.revision) + " (If-Match): reload it and try again");
      }
      return;
    }
  }
}

// Observations add to counts; a count they took past what a PUT may set (1e9) is refused as a
// PUT of it would be, and the write's transaction with it.
void check_counts_bounded(Database& db, const char* table, const char* owner, std::int64_t id,
                          const GraspDistribution& added, const std::string& what) {
  Statement over(db, std::string("SELECT count FROM ") + table + " WHERE " + owner +
                         " = ?1 AND grasp = ?2 AND count > 1e9");
  for (const auto& [grasp, count] : added) {
    over.bind(1, id).bind(2, grasp);
    if (over.step()) {
      throw Error(ErrorCode::kInvalidInput, "the observations would take the count of '" + grasp +
                                                "' on " + what + " over 1e9");
    }
    over.reset();
  }
}

bool has_rows(Database& db, const char* sql, std::int64_t id) {
  Statement statement(db, sql);
  statement.bind(1, id);
  return statement.step();
}

bool object_has_affordance(Database& db, std::int64_t id) {
  return has_rows(db, "SELECT 1 FROM counts WHERE object_id = ?1 LIMIT 1", id) ||
         has_rows(db, "SELECT 1 FROM distributions WHERE object_id = ?1 LIMIT 1", id);
}

bool task_has_affordance(Database& db, std::int64_t id) {
  return has_rows(db, "SELECT 1 FROM task_counts WHERE task_id = ?1 LIMIT 1", id) ||
         has_rows(db, "SELECT 1 FROM task_distributions WHERE task_id = ?1 LIMIT 1", id);
}

// A new object takes up the annotations that name it but were left without an object (it did not
// exist yet, or an object of that name was deleted): they are listed and rebuilt from under it
// again, but their counts are not in its counts until a rebuild counts them. The annotations
// without an object are read through their index; their names are folded here, as name_key folds.
void adopt_annotations(Database& db, std::int64_t id, const std::string& name) {
  Statement adopt(
      db,
      "UPDATE annotations SET object_id = ?1, object = ?2, counted = 0, task_counted = 0 "
      "WHERE object_id IS NULL AND object = ?3");
  for (const std::string& spelling : unlinked_names(db, name_key(name))) {
    adopt.bind(1, id).bind(2, name).bind(3, spelling).run();
    adopt.reset();
  }
}

// The object's annotations for the task keyed as `task` no longer count in it: its counts were
// replaced or it was deleted. The annotations' task names are folded here, as name_key folds.
void uncount_task_labels(Database& db, std::int64_t object_id, const std::string& task) {
  const std::string key = name_key(task);
  std::vector<std::int64_t> labels;
  Statement read(db, "SELECT id, task FROM annotations WHERE object_id = ?1 AND task_counted = 1");
  read.bind(1, object_id);
  while (read.step()) {
    if (name_key(read.column_text(1)) == key) labels.push_back(read.column_int(0));
  }
  Statement uncount(db, "UPDATE annotations SET task_counted = 0 WHERE id = ?1");
  for (std::int64_t label : labels) {
    uncount.bind(1, label).run();
    uncount.reset();
  }
}

}  // namespace

std::optional<std::int64_t> owner_of(Database& db, const std::string& key) {
  Statement statement(db,
                      "SELECT id FROM objects WHERE key = ?1 "
                      "UNION ALL SELECT object_id FROM aliases WHERE key = ?1 LIMIT 1");
  statement.bind(1, key);
  if (!statement.step()) return std::nullopt;
  return statement.column_int(0);
}

// Both keys are indexed (objects.key UNIQUE, aliases.key PRIMARY KEY): no table is scanned.
const char kKeyOwnerSql[] =
    "SELECT id, name, NULL FROM objects WHERE key = ?1 "
    "UNION ALL SELECT objects.id, objects.name, aliases.alias FROM aliases "
    "JOIN objects ON objects.id = aliases.object_id WHERE aliases.key = ?1 "
    "LIMIT 1";

std::optional<KeyOwner> key_owner(Database& db, std::string_view name) {
  Statement statement(db, kKeyOwnerSql);
  statement.bind(1, name_key(name));
  if (!statement.step()) return std::nullopt;
  KeyOwner owner;
  owner.id = statement.column_int(0);
  owner.name = statement.column_text(1);
  if (!statement.column_is_null(2)) owner.alias = statement.column_text(2);
  return owner;
}

std::optional<std::int64_t> written_object(Database& db, const std::string& name,
                                           WriteMatch match) {
  const std::optional<KeyOwner> owner = key_owner(db, name);
  if (!owner) return std::nullopt;
  std::string why;
  if (owner->alias && match != WriteMatch::kNameOrAlias) {
    why = "'" + name + (*owner->alias == name ? "' is" : "' matches '" + *owner->alias + "',") +
          " an alias of '" + owner->name + "'";
  } else if (!owner->alias && match == WriteMatch::kExactName && owner->name != name) {
    why = "'" + name + "' is another spelling of '" + owner->name + "'";
  } else {
    return owner->id;
  }
  // A CSV import (kSameSpelling) is fixed in the file; every other write in the URL.
  throw Error(ErrorCode::kConflict,
              why + (match == WriteMatch::kSameSpelling
                         ? "; name the column '" + owner->name + "': nothing was imported"
                         : "; write to /v1/objects/" + owner->name));
}

ObjectAffordance load(Database& db, std::int64_t id) {
  ObjectAffordance object;
  Statement row(db, "SELECT name, revision FROM objects WHERE id = ?1");
  row.bind(1, id);
  if (!row.step()) throw Error(ErrorCode::kInternal, "object vanished inside a transaction");
  object.name = row.column_text(0);
  object.revision = row.column_int(1);
  Statement aliases(db, "SELECT alias FROM aliases WHERE object_id = ?1 ORDER BY alias");
  aliases.bind(1, id);
  while (aliases.step()) object.aliases.push_back(aliases.column_text(0));
  object.counts = load_values(db, "SELECT grasp, count FROM counts WHERE object_id = ?1", id);
  GraspDistribution distribution =
      load_values(db, "SELECT grasp, probability FROM distributions WHERE object_id = ?1", id);
  if (!distribution.empty()) object.distribution = std::move(distribution);
  Statement tasks(db, "SELECT id, name, revision FROM tasks WHERE object_id = ?1 ORDER BY key");
  tasks.bind(1, id);
  while (tasks.step()) {
    TaskAffordance task;
    const std::int64_t task_id = tasks.column_int(0);
    task.name = tasks.column_text(1);
    task.revision = tasks.column_int(2);
    task.counts =
        load_values(db, "SELECT grasp, count FROM task_counts WHERE task_id = ?1", task_id);
    GraspDistribution values = load_values(
        db, "SELECT grasp, probability FROM task_distributions WHERE task_id = ?1", task_id);
    if (!values.empty()) task.distribution = std::move(values);
    object.tasks.push_back(std::move(task));
  }
  return object;
}

std::optional<std::int64_t> written_task(Database& db, std::int64_t object_id,
                                         const std::string& object, const std::string& task,
                                         bool exact) {
  Statement statement(db, "SELECT id, name FROM tasks WHERE object_id = ?1 AND key = ?2");
  statement.bind(1, object_id).bind(2, name_key(task));
  if (!statement.step()) return std::nullopt;
  const std::string stored = statement.column_text(1);
  if (exact && stored != task) {
    throw Error(ErrorCode::kConflict, "'" + task + "' is another spelling of the task '" + stored +
                                          "'; write to /v1/objects/" + object + "/tasks/" + stored);
  }
  return statement.column_int(0);
}

void check_task_precondition(Database& db, const Precondition& precondition,
                             const std::optional<std::int64_t>& id, const std::string& name) {
  check_row_precondition(db, precondition, id, "tasks", "task '" + name + "'");
}

TaskWriteResult apply_task_change(Database& db, const TaskChange& change, std::int64_t revision) {
  const std::optional<std::int64_t> object_id = written_object(db, change.object, change.match);
  if (!object_id) {
    throw Error(ErrorCode::kNotFound,
                "no object named '" + change.object + "'" +
                    (change.match == WriteMatch::kExactName
                         ? std::string()
                         : ": give it a column of its own, with no task, before its tasks"));
  }
  std::optional<std::int64_t> id = written_task(db, *object_id, change.object, change.task,
                                                change.match == WriteMatch::kExactName);
  check_task_precondition(db, change.precondition, id, change.task);
  TaskWriteResult result;
  if (!id) {
    if (!change.create_if_missing) {
      throw Error(ErrorCode::kNotFound,
                  "'" + change.object + "' has no task named '" + change.task + "'");
    }
    Statement insert(db,
                     "INSERT INTO tasks (object_id, key, name, revision) VALUES (?1, ?2, ?3, ?4) "
                     "RETURNING id");
    insert.bind(1, *object_id)
        .bind(2, name_key(change.task))
        .bind(3, change.task)
        .bind(4, revision);
    insert.step();
    id = insert.column_int(0);
    result.created = true;
  }
  if (change.counts) {
    replace_values(db, "task_counts", "count", *id, *change.counts, "task_id");
    uncount_task_labels(db, *object_id, change.task);
  }
  if (change.distribution) {
    replace_values(db, "task_distributions", "probability", *id,
                   change.distribution->value_or(GraspDistribution{}), "task_id");
  }
  Statement add(
      db,
      "INSERT INTO task_counts (task_id, grasp, count) VALUES (?1, ?2, ?3) "
      "ON CONFLICT (task_id, grasp) DO UPDATE SET count = task_counts.count + excluded.count");
  for (const auto& [grasp, count] : change.add_counts) {
    add.bind(1, *id).bind(2, grasp).bind(3, count).run();
    add.reset();
  }
  check_counts_bounded(db, "task_counts", "task_id", *id, change.add_counts,
                       "task '" + change.task + "'");
  if (!task_has_affordance(db, *id)) {
    throw Error(ErrorCode::kConflict, "the task '" + change.task + "' of '" + change.object +
                                          "' would have no affordance, neither counts nor a "
                                          "distribution: give it \"counts\" or \"affordance\", "
                                          "or delete it");
  }
  Statement(db, "UPDATE tasks SET revision = ?1 WHERE id = ?2")
      .bind(1, revision)
      .bind(2, *id)
      .run();
  touch(db, *object_id, revision);
  result.object = load(db, *object_id);
  for (const TaskAffordance& task : result.object.tasks) {
    if (name_key(task.name) == name_key(change.task)) result.task = task;
  }
  return result;
}

void remove_task(Database& db, const std::string& object, const std::string& task,
                 const Precondition& precondition, std::int64_t revision) {
  const std::optional<std::int64_t> object_id = written_object(db, object, WriteMatch::kExactName);
  if (!object_id) throw Error(ErrorCode::kNotFound, "no object named '" + object + "'");
  const std::optional<std::int64_t> id = written_task(db, *object_id, object, task);
  check_task_precondition(db, precondition, id, task);
  if (!id) throw Error(ErrorCode::kNotFound, "'" + object + "' has no task named '" + task + "'");
  Statement(db, "DELETE FROM tasks WHERE id = ?1").bind(1, *id).run();
  uncount_task_labels(db, *object_id, task);
  touch(db, *object_id, revision);
}

std::int64_t current_revision(Database& db) {
  Statement statement(db, "SELECT value FROM meta WHERE key = 'revision'");
  statement.step();
  return statement.column_int(0);
}

std::int64_t bump_revision(Database& db) {
  Statement(db, "UPDATE meta SET value = value + 1 WHERE key = 'revision'").run();
  return current_revision(db);
}

std::vector<std::string> unlinked_names(Database& db, const std::string& key) {
  std::vector<std::string> names;
  Statement unlinked(db, "SELECT DISTINCT object FROM annotations WHERE object_id IS NULL");
  while (unlinked.step()) {
    std::string name = unlinked.column_text(0);
    if (name_key(name) == key) names.push_back(std::move(name));
  }
  return names;
}

void check_precondition(Database& db, const Precondition& precondition,
                        const std::optional<std::int64_t>& id, const std::string& name) {
  check_row_precondition(db, precondition, id, "objects", "'" + name + "'");
}

WriteResult apply_change(Database& db, const ObjectChange& change, std::int64_t revision) {
  std::optional<std::int64_t> id = written_object(db, change.name, change.match);
  check_precondition(db, change.precondition, id, change.name);
  WriteResult result;
  if (!id) {
    if (!change.create_if_missing) {
      throw Error(ErrorCode::kNotFound, "no object or alias named '" + change.name + "'");
    }
    Statement insert(db,
                     "INSERT INTO objects (key, name, revision) VALUES (?1, ?2, ?3) RETURNING id");
    insert.bind(1, name_key(change.name)).bind(2, change.name).bind(3, revision).step();
    id = insert.column_int(0);
    result.created = true;
  }
  if (change.rename_to) {
    const std::string key = name_key(*change.rename_to);
    claim_key(db, key, *id, *change.rename_to);
    Statement(db, "DELETE FROM aliases WHERE key = ?1").bind(1, key).run();
    Statement(db, "UPDATE objects SET key = ?1, name = ?2 WHERE id = ?3")
        .bind(1, key)
        .bind(2, *change.rename_to)
        .bind(3, *id)
        .run();
  }
  if (change.aliases) {
    Statement(db, "DELETE FROM aliases WHERE object_id = ?1").bind(1, *id).run();
    Statement insert(db, "INSERT INTO aliases (key, alias, object_id) VALUES (?1, ?2, ?3)");
    for (const auto& alias : *change.aliases) {
      const std::string key = name_key(alias);
      claim_key(db, key, *id, alias);
      if (owner_of(db, key)) continue;  // the object's own name
      insert.bind(1, key).bind(2, alias).bind(3, *id).run();
      insert.reset();
    }
  }
  if (result.created) adopt_annotations(db, *id, change.name);
  if (change.counts) {
    replace_values(db, "counts", "count", *id, *change.counts);
    Statement(db, "UPDATE annotations SET counted = 0 WHERE object_id = ?1").bind(1, *id).run();
  }
  if (change.distribution) {
    replace_values(db, "distributions", "probability", *id,
                   change.distribution->value_or(GraspDistribution{}));
  }
  Statement add(
      db,
      "INSERT INTO counts (object_id, grasp, count) VALUES (?1, ?2, ?3) "
      "ON CONFLICT (object_id, grasp) DO UPDATE SET count = counts.count + excluded.count");
  for (const auto& [grasp, count] : change.add_counts) {
    add.bind(1, *id).bind(2, grasp).bind(3, count).run();
    add.reset();
  }
  check_counts_bounded(db, "counts", "object_id", *id, change.add_counts,
                       "'" + change.rename_to.value_or(change.name) + "'");
  if (!object_has_affordance(db, *id)) {
    const std::string name = change.rename_to.value_or(change.name);
    throw Error(ErrorCode::kConflict, "'" + name +
                                          "' would have no affordance, neither counts nor a "
                                          "distribution: give it \"counts\" or \"affordance\", "
                                          "or delete it");
  }
  Statement(db, "UPDATE objects SET revision = ?1 WHERE id = ?2")
      .bind(1, revision)
      .bind(2, *id)
      .run();
  result.object = load(db, *id);
  return result;
}

void add_count(Database& db, std::int64_t object_id, const std::string& grasp, double delta) {
  if (delta > 0.0) {
    Statement(db,
              "INSERT INTO counts (object_id, grasp, count) VALUES (?1, ?2, ?3) "
              "ON CONFLICT (object_id, grasp) DO UPDATE SET count = counts.count + excluded.count")
        .bind(1, object_id)
        .bind(2, grasp)
        .bind(3, delta)
        .run();
    return;
  }
  // A count taken to zero (or a floating-point ghost of it) is removed, not stored as zero.
  Statement(db, "DELETE FROM counts WHERE object_id = ?1 AND grasp = ?2 AND count + ?3 < 1e-9")
      .bind(1, object_id)
      .bind(2, grasp)
      .bind(3, delta)
      .run();
  Statement(db, "UPDATE counts SET count = count + ?3 WHERE object_id = ?1 AND grasp = ?2")
      .bind(1, object_id)
      .bind(2, grasp)
      .bind(3, delta)
      .run();
}

void add_task_count(Database& db, std::int64_t object_id, const std::string& task,
                    const std::string& grasp, double delta) {
  if (task.empty()) return;
  Statement find(db, "SELECT id FROM tasks WHERE object_id = ?1 AND key = ?2");
  find.bind(1, object_id).bind(2, name_key(task));
  if (!find.step()) return;
  const std::int64_t id = find.column_int(0);
  Statement(db, "DELETE FROM task_counts WHERE task_id = ?1 AND grasp = ?2 AND count + ?3 < 1e-9")
      .bind(1, id)
      .bind(2, grasp)
      .bind(3, delta)
      .run();
  Statement(db, "UPDATE task_counts SET count = count + ?3 WHERE task_id = ?1 AND grasp = ?2")
      .bind(1, id)
      .bind(2, grasp)
      .bind(3, delta)
      .run();
}

bool drop_if_empty(Database& db, std::int64_t object_id, const std::string& task) {
  if (!task.empty()) {
    Statement find(db, "SELECT id FROM tasks WHERE object_id = ?1 AND key = ?2");
    find.bind(1, object_id).bind(2, name_key(task));
    if (find.step() && !task_has_affordance(db, find.column_int(0))) {
      Statement(db, "DELETE FROM tasks WHERE id = ?1").bind(1, find.column_int(0)).run();
    }
  }
  if (object_has_affordance(db, object_id)) return false;
  Statement(db, "DELETE FROM objects WHERE id = ?1").bind(1, object_id).run();
  return true;
}

void touch(Database& db, std::int64_t object_id, std::int64_t revision) {
  Statement(db, "UPDATE objects SET revision = ?1 WHERE id = ?2")
      .bind(1, revision)
      .bind(2, object_id)
      .run();
}

}  // namespace grasp::affordance_rows
