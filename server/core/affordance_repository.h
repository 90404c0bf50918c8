#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "affordance.h"

namespace grasp {

// A condition a write checks inside its transaction (HTTP If-Match / If-None-Match).
struct Precondition {
  enum class Kind { kNone, kExists, kAbsent, kRevision };
  Kind kind = Kind::kNone;
  std::int64_t revision = 0;  // for kRevision
};

// How the name of a write must match the object it changes. Reads match any name or alias by
// name_key(); a write that matched that way could change an object it does not name (a DELETE of
// "cup" deleting the mug), so writes say how much forgiveness they take. When the name matches an
// object by more than the write allows, the write is a conflict that names the object, and nothing
// is written.
enum class WriteMatch {
  kExactName,     // the object's name byte for byte: every write a client addresses by name
  kSameSpelling,  // the object's name up to name_key(), not an alias: CSV columns ("Mug", "mug")
  kNameOrAlias,   // any name or alias, as reads do: an annotation counts toward what it names
};

// One validated change to one object. Fields left unset are kept as they are.
struct ObjectChange {
  std::string name;                                 // the object to change, or to create
  WriteMatch match = WriteMatch::kExactName;        // how `name` must match an existing object
  std::optional<std::string> rename_to;             // a new name for an existing object
  std::optional<std::vector<std::string>> aliases;  // replaces all aliases
  std::optional<GraspDistribution> counts;          // replaces all counts
  std::optional<std::optional<GraspDistribution>> distribution;  // sets, or clears with nullopt
  GraspDistribution add_counts;  // observations added after the replacements above
  bool create_if_missing = true;
  Precondition precondition;
};

// A name or alias and the object it belongs to.
struct NameMatch {
  std::string object;   // the object's name
  std::string matched;  // the object's name or the alias that matched, as stored
};

struct WriteResult {
  ObjectAffordance object;
  bool created = false;
};

// One validated change to one task of one object. Fields left unset are kept as they are.
struct TaskChange {
  std::string object;  // the object's name; it must exist
  std::string task;    // the task to change, or to create
  // How `object` must match (as ObjectChange::match); unless kExactName, `task` may also be
  // another spelling of a stored task (a CSV column), which is otherwise a conflict.
  WriteMatch match = WriteMatch::kExactName;
  std::optional<GraspDistribution> counts;                       // replaces all counts
  std::optional<std::optional<GraspDistribution>> distribution;  // sets, or clears with nullopt
  GraspDistribution add_counts;  // observations added after the replacements above
  bool create_if_missing = true;
  Precondition precondition;  // on the task: its revision, its existence
  // Where an import read it ("CSV line 1: column 3"): a missing object is then the file's
  // mistake, invalid_input naming the place, not not_found. Empty for a request's own task.
  std::string origin = {};
};

struct TaskWriteResult {
  ObjectAffordance object;  // with all its tasks
  TaskAffordance task;      // as written
  bool created = false;
};

// Persistence for the affordance database. Implementations make every call atomic and bump the
// database revision once per successful write call.
class AffordanceRepository {
 public:
  virtual ~AffordanceRepository() = default;

  // The object whose name or alias has the same name_key() as `name`; nullopt if none.
  virtual std::optional<ObjectAffordance> find(std::string_view name) const = 0;
  // Like find, but only the object's name and the name or alias that matched, as stored: one
  // indexed lookup, for name resolution, which asks it of every word it tries.
  virtual std::optional<NameMatch> find_name(std::string_view name) const = 0;
  // Every object, ordered by name.
  virtual std::vector<ObjectAffordance> list() const = 0;
  // The database revision: increases with every write.
  virtual std::int64_t revision() const = 0;

  // Applies the change, or nothing: not_found when the object is missing and may not be created,
  // precondition_failed when the precondition does not hold, conflict when the name matches an
  // object only more forgivingly than change.match allows, or a new name or alias is taken by
  // another object.
  virtual WriteResult apply(const ObjectChange& change) = 0;
  // Applies all changes in one transaction; with replace_all, objects not named are deleted.
  virtual void apply_all(const std::vector<ObjectChange>& changes, bool replace_all) = 0;
  // How import_all writes: see there.
  struct ImportOptions {
    bool replace_all = false;    // objects not named are deleted
    bool replace_tasks = false;  // with replace_all, tasks not named are deleted too
    // On the whole table (its revision, the ETag of GET /v1/affordances.csv): kRevision fails
    // once anything changed since, kAbsent always (the table exists), kExists never.
    Precondition precondition;
  };
  // Like apply_all, then the task changes, in the same transaction. A change whose distribution
  // is what an object (or task) of counts already affords, to the CSV's printed precision, is
  // left out, so that an export imported again keeps those counts and labels go on moving them.
  // An (object, task) pair named twice is a conflict.
  virtual void import_all(const std::vector<ObjectChange>& changes,
                          const std::vector<TaskChange>& tasks, const ImportOptions& options) = 0;
  // Deletes the object whose name is exactly `name` (kExactName); not_found, conflict and
  // precondition_failed as for apply.
  virtual void remove(std::string_view name, const Precondition& precondition) = 0;

  // Applies a task change, or nothing: not_found when the object is missing, or the task is and
  // may not be created; conflict when either name matches only more forgivingly than exactly;
  // precondition_failed as for apply, on the task. The object's revision moves with its task's.
  virtual TaskWriteResult apply_task(const TaskChange& change) = 0;
  // Deletes the task named exactly `task` of the object named exactly `object`; errors as above.
  virtual void remove_task(std::string_view object, std::string_view task,
                           const Precondition& precondition) = 0;
};

}  // namespace grasp
