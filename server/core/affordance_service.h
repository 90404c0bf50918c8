#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "affordance_csv.h"
#include "affordance_repository.h"

namespace grasp {

// An edit of one object as a client asked for it: grasp names not yet resolved, values not yet
// checked. Unset fields are kept as they are.
struct ObjectEdit {
  std::string name;
  std::optional<std::string> rename_to;
  std::optional<std::vector<std::string>> aliases;
  std::optional<NamedValues> counts;
  std::optional<std::optional<NamedValues>> distribution;  // nullopt inside clears it
};

// An edit of one task of one object, as a client asked for it. Unset fields are kept.
struct TaskEdit {
  std::string object;
  std::string task;
  std::optional<NamedValues> counts;
  std::optional<std::optional<NamedValues>> distribution;  // nullopt inside clears it
};

struct Observation {
  std::string grasp;
  double count = 1.0;
};

struct ImportSummary {
  std::size_t objects = 0;  // columns of an object's own affordance
  std::size_t tasks = 0;    // columns of a task
  std::size_t grasp_types = 0;
  std::int64_t revision = 0;
};

// Validates edits of the affordance database and hands them to the repository. Every method is
// all-or-nothing: on an error nothing is written.
class AffordanceService {
 public:
  explicit AffordanceService(AffordanceRepository& repository) : repository_(repository) {}

  std::vector<ObjectAffordance> list() const { return repository_.list(); }
  std::int64_t revision() const { return repository_.revision(); }
  // Any name or alias, compared by name_key(); not_found when neither matches.
  ObjectAffordance get(std::string_view name) const;

  // put, add_observations and remove name the object exactly: byte for byte its name, once the
  // name is trimmed as every name is. A name that is not, but matches an object forgivingly (an
  // alias, another case or spacing), is a conflict naming that object, and nothing is written; a
  // name that matches nothing is a new object.
  WriteResult put(const ObjectEdit& edit, const Precondition& precondition);
  // Adds counts, creating the object when it is new: the paper's way of building an affordance.
  WriteResult add_observations(std::string_view name, const std::vector<Observation>& observations,
                               const Precondition& precondition);
  void remove(std::string_view name, const Precondition& precondition);

  // Each CSV column becomes the object's explicit distribution. A column may spell an object's
  // name differently ("Mug" for "mug"), as the reference implementation's files do, but a column
  // that is an alias is a conflict. Without replace_all the other objects are kept; with it they
  // are deleted. A task column (the task layout) becomes the task's explicit distribution; its
  // object must have a column of its own or already exist; with replace_all and a file in the task
  // layout, tasks not named are deleted (a file in the reference layout says nothing of tasks, and
  // leaves those of the objects it keeps). A column that only repeats what an object's (or task's)
  // counts afford leaves the counts as they are (an export imported again changes nothing), and
  // `precondition` is on the whole table's revision.
  ImportSummary import_csv(std::string_view csv, bool replace_all,
                           const Precondition& precondition = {});
  // The reference layout, or with_tasks the task layout (affordance_csv.h).
  std::string export_csv(AffordanceKind kind, bool with_tasks = false) const;

  // The object (any name or alias) and its task (by name_key()); not_found naming the object's
  // tasks when it has no such task.
  std::pair<ObjectAffordance, TaskAffordance> get_task(std::string_view object,
                                                       std::string_view task) const;
  // The task writes name the object and the task exactly, as put does the object; the object
  // must exist (not_found otherwise), a task that does not is created.
  TaskWriteResult put_task(const TaskEdit& edit, const Precondition& precondition);
  TaskWriteResult add_task_observations(std::string_view object, std::string_view task,
                                        const std::vector<Observation>& observations,
                                        const Precondition& precondition);
  void remove_task(std::string_view object, std::string_view task,
                   const Precondition& precondition);

 private:
  AffordanceRepository& repository_;
};

// The trimmed name; invalid_input, naming the field `what`, when it is empty, longer than
// kMaxNameBytes, has control characters or is only spaces and punctuation (its name_key() is
// empty).
std::string validate_object_name(std::string_view name, std::string_view what = "object name");

// The trimmed task name, checked as validate_object_name checks names (the field is "task").
std::string validate_task_name(std::string_view task);

// Resolves grasp names to ids and checks values: finite, non-negative, not all zero, each grasp
// once. `what` names the field in error messages ("counts", "affordance").
GraspDistribution validate_grasp_values(const NamedValues& values, std::string_view what);

}  // namespace grasp
