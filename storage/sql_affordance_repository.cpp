#include "sql_affordance_repository.h"

#include <cmath>
#include <optional>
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
  ImportOptions options;
  options.replace_all = replace_all;
  options.replace_tasks = replace_all;
  import_all(changes, {}, options);
}

namespace {

// Whether `distribution` is what counts already afford, as the CSV prints it (8 significant
// digits): normalized counts, or equal weight over the grasps counted (the two kinds of export).
bool counts_afford(const GraspDistribution& counts,
                   const std::optional<GraspDistribution>& explicit_distribution,
                   const GraspDistribution& distribution) {
  if (counts.empty() || explicit_distribution) return false;
  double total = 0.0;
  for (const auto& [grasp, p] : distribution) total += p;
  if (!(total > 0.0)) return false;
  const auto same = [&](const GraspDistribution& afforded) {
    std::set<std::string> grasps;
    for (const auto& [grasp, p] : afforded) grasps.insert(grasp);
    for (const auto& [grasp, p] : distribution) grasps.insert(grasp);
    for (const std::string& grasp : grasps) {
      const auto a = afforded.find(grasp);
      const auto d = distribution.find(grasp);
      const double want = a == afforded.end() ? 0.0 : a->second;
      const double got = d == distribution.end() ? 0.0 : d->second / total;
      if (std::abs(want - got) > 1e-7) return false;
    }
    return true;
  };
  ObjectAffordance held;
  held.counts = counts;
  return same(affordance_of(held, AffordanceKind::kVaried)) ||
         same(affordance_of(held, AffordanceKind::kUniform));
}

// The object (and task) a column names, left as it is.
struct Kept {
  std::int64_t object_id = 0;
  std::string object_name;
  std::int64_t task_id = 0;
};

// The object a change would write, when it holds counts its column only repeats.
std::optional<Kept> repeated_object(Database& db, const ObjectChange& change) {
  if (!change.distribution || !*change.distribution) return std::nullopt;
  const auto id = rows::written_object(db, change.name, change.match);
  if (!id) return std::nullopt;
  const ObjectAffordance held = rows::load(db, *id);
  if (!counts_afford(held.counts, held.distribution, **change.distribution)) return std::nullopt;
  return Kept{*id, held.name};
}

// Likewise for a task column, whose task's counts already afford it.
std::optional<Kept> repeated_task(Database& db, const TaskChange& change) {
  if (!change.distribution || !*change.distribution) return std::nullopt;
  const auto object_id = rows::written_object(db, change.object, change.match);
  if (!object_id) return std::nullopt;
  const ObjectAffordance held = rows::load(db, *object_id);
  const TaskAffordance* task = find_task(held, change.task);
  if (!task || task->name != change.task ||
      !counts_afford(task->counts, task->distribution, **change.distribution)) {
    return std::nullopt;
  }
  return Kept{*object_id, held.name, *rows::written_task(db, *object_id, held.name, task->name)};
}

void check_table_precondition(Database& db, const Precondition& precondition) {
  using Kind = Precondition::Kind;
  if (precondition.kind == Kind::kAbsent) {
    throw Error(ErrorCode::kPreconditionFailed, "the affordance table exists (If-None-Match)");
  }
  if (precondition.kind != Kind::kRevision) return;
  if (const std::int64_t now = rows::current_revision(db); now != precondition.revision) {
    throw Error(ErrorCode::kPreconditionFailed, "the affordance table is at revision " +
                                                    std::to_string(now) + ", not " +
                                                    std::to_string(precondition.revision) +
                                                    " (If-Match): export it again and retry");
  }
}

}  // namespace

void SqlAffordanceRepository::import_all(const std::vector<ObjectChange>& changes,
                                         const std::vector<TaskChange>& tasks,
                                         const ImportOptions& options) {
  connection_->with([&](Database& db) {
    sql::Transaction transaction(db);
    check_table_precondition(db, options.precondition);
    const std::int64_t revision = rows::bump_revision(db);
    std::set<std::int64_t> touched;
    for (const auto& change : changes) {
      const std::optional<Kept> kept = repeated_object(db, change);
      const std::string name =
          kept ? kept->object_name : rows::apply_change(db, change, revision).object.name;
      const std::int64_t id = kept ? kept->object_id : *rows::owner_of(db, name_key(name));
      if (!touched.insert(id).second) {
        throw Error(ErrorCode::kConflict, "'" + change.name +
                                              "' names the same object as an earlier column (" +
                                              name + "): nothing was imported");
      }
    }
    std::set<std::int64_t> touched_tasks;
    for (const auto& task : tasks) {
      std::optional<Kept> kept = repeated_task(db, task);
      if (!kept) {
        const TaskWriteResult written = [&] {
          try {
            return rows::apply_task_change(db, task, revision);
          } catch (const Error& e) {
            if (e.code() != ErrorCode::kNotFound || task.origin.empty()) throw;
            throw Error(ErrorCode::kInvalidInput, task.origin + ": " + e.what());
          }
        }();
        kept = Kept{*rows::owner_of(db, name_key(written.object.name)), written.object.name};
        kept->task_id =
            *rows::written_task(db, kept->object_id, kept->object_name, written.task.name);
      }
      touched.insert(kept->object_id);
      if (!touched_tasks.insert(kept->task_id).second) {
        throw Error(ErrorCode::kConflict, "'" + task.object + "' with task '" + task.task +
                                              "' names the same task as an earlier column (" +
                                              kept->object_name + ", " + task.task +
                                              "): nothing was imported");
      }
    }
    if (options.replace_all && options.replace_tasks) {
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
    }
    if (options.replace_all) {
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
