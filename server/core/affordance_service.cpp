#include "affordance_service.h"

#include <cmath>
#include <set>

#include "error.h"
#include "grasp_taxonomy.h"
#include "name_key.h"

namespace grasp {
namespace {

// The name of something to delete: without its surrounding spaces and tabs, and checked as any
// name read is, without the rules a new name must meet, so that a name written before a rule can
// still be deleted.
std::string name_to_remove(std::string_view name, std::string_view what) {
  const auto first = name.find_first_not_of(" \t");
  const auto last = name.find_last_not_of(" \t");
  const std::string trimmed =
      first == std::string_view::npos ? "" : std::string(name.substr(first, last - first + 1));
  if (trimmed.empty()) throw Error(ErrorCode::kInvalidInput, std::string(what) + " is empty");
  check_name(trimmed, what);
  return trimmed;
}

constexpr std::size_t kMaxAliases = 50;
// Counts past this are a typo or an attack, and would swamp every other observation.
constexpr double kMaxValue = 1e9;

std::vector<std::string> validate_aliases(const std::vector<std::string>& aliases,
                                          const std::string& name) {
  if (aliases.size() > kMaxAliases) {
    throw Error(ErrorCode::kInvalidInput,
                "at most " + std::to_string(kMaxAliases) + " aliases per object");
  }
  std::vector<std::string> out;
  std::set<std::string> keys = {name_key(name)};
  for (const auto& alias : aliases) {
    std::string valid = validate_object_name(alias, "alias");
    if (keys.insert(name_key(valid)).second) out.push_back(std::move(valid));
  }
  return out;
}

GraspDistribution validate_observations(const std::vector<Observation>& observations) {
  if (observations.empty()) throw Error(ErrorCode::kInvalidInput, "no observations given");
  NamedValues values;
  for (const auto& observation : observations) {
    if (!(observation.count > 0.0)) {
      throw Error(ErrorCode::kInvalidInput, "an observation's count must be above zero");
    }
    values.emplace_back(observation.grasp, observation.count);
  }
  return validate_grasp_values(values, "observations");
}

std::string task_names(const ObjectAffordance& object) {
  if (object.tasks.empty()) return "it has none";
  std::string out = "its tasks: ";
  for (std::size_t i = 0; i < object.tasks.size(); ++i) {
    out += (i ? ", " : "") + object.tasks[i].name;
  }
  return out;
}

}  // namespace

std::string validate_object_name(std::string_view name, std::string_view what) {
  const std::string trimmed = name_to_remove(name, what);  // trimmed, and checked as reads are
  const std::string field(what);
  // A name is a path segment (/v1/objects/{name}/tasks/{task}), and the HTTP library decodes %2F
  // before routing: a name holding '/' could be written but never read, edited or deleted again.
  if (trimmed.find('/') != std::string::npos) {
    throw Error(ErrorCode::kInvalidInput,
                field + " '" + trimmed + "' has a '/', which no path could name");
  }
  if (name_key(trimmed).empty()) {
    throw Error(ErrorCode::kInvalidInput,
                field + " '" + trimmed + "' is only spaces and punctuation");
  }
  if (begins_with_combining_mark(trimmed)) {
    throw Error(ErrorCode::kInvalidInput,
                field +
                    " begins with a combining mark, a variation selector or a skin-tone modifier, "
                    "which would join "
                    "whatever is shown before it");
  }
  return trimmed;
}

std::string validate_task_name(std::string_view task) { return validate_object_name(task, "task"); }

GraspDistribution validate_grasp_values(const NamedValues& values, std::string_view what) {
  const std::string field(what);
  GraspDistribution out;
  std::set<std::string> seen;
  double sum = 0.0;
  for (const auto& [name, value] : values) {
    const GraspType& type = resolve_grasp_type(name);
    const std::string id(type.id);
    if (!seen.insert(id).second) {
      throw Error(ErrorCode::kInvalidInput, field + ": grasp type '" + id + "' is given twice");
    }
    if (!std::isfinite(value)) {
      throw Error(ErrorCode::kInvalidInput, field + ": value for '" + id + "' is not finite");
    }
    if (value < 0.0) {
      throw Error(ErrorCode::kInvalidInput, field + ": value for '" + id + "' is negative");
    }
    if (value > kMaxValue) {
      throw Error(ErrorCode::kInvalidInput, field + ": value for '" + id + "' is over 1e9");
    }
    if (value > 0.0) out[id] = value;
    sum += value;
  }
  if (!(sum > 0.0)) {
    throw Error(ErrorCode::kInvalidInput, field + ": needs at least one grasp type above zero");
  }
  return out;
}

ObjectAffordance AffordanceService::get(std::string_view name) const {
  check_name(name, "object");
  if (auto object = repository_.find(name)) return *object;
  throw Error(ErrorCode::kNotFound, "no object or alias named '" + std::string(name) + "'");
}

WriteResult AffordanceService::put(const ObjectEdit& edit, const Precondition& precondition) {
  ObjectChange change;
  change.name = validate_object_name(edit.name);
  change.precondition = precondition;
  if (edit.rename_to) {
    std::string new_name = validate_object_name(*edit.rename_to);
    if (new_name != change.name) change.rename_to = std::move(new_name);
  }
  if (edit.aliases) {
    change.aliases = validate_aliases(*edit.aliases, change.rename_to.value_or(change.name));
  }
  if (edit.counts) change.counts = validate_grasp_values(*edit.counts, "counts");
  if (edit.distribution) {
    change.distribution.emplace();
    if (*edit.distribution)
      *change.distribution = validate_grasp_values(**edit.distribution, "affordance");
  }
  // A new object must say what its affordance is; an existing one may just change aliases.
  const bool has_affordance =
      (change.counts && !change.counts->empty()) || (change.distribution && *change.distribution);
  if (!has_affordance && !repository_.find(change.name)) {
    if (change.rename_to) {
      throw Error(ErrorCode::kNotFound, "no object named '" + change.name + "' to rename");
    }
    throw Error(ErrorCode::kInvalidInput,
                "a new object needs \"counts\" or \"affordance\" with at least one grasp type");
  }
  change.create_if_missing = has_affordance && !change.rename_to;
  return repository_.apply(change);
}

WriteResult AffordanceService::add_observations(std::string_view name,
                                                const std::vector<Observation>& observations,
                                                const Precondition& precondition) {
  ObjectChange change;
  change.name = validate_object_name(name);
  change.add_counts = validate_observations(observations);
  change.precondition = precondition;
  return repository_.apply(change);
}

void AffordanceService::remove(std::string_view name, const Precondition& precondition) {
  repository_.remove(name_to_remove(name, "object name"), precondition);
}

ImportSummary AffordanceService::import_csv(std::string_view csv, bool replace_all,
                                            const Precondition& precondition) {
  const std::vector<CsvColumn> columns = parse_affordance_csv(csv);
  std::vector<ObjectChange> changes;
  std::vector<TaskChange> tasks;
  // A name refused says where it is, as a number does: the header's line, or the task row's.
  const auto named = [](std::size_t line, const CsvColumn& column, const std::string& name,
                        std::string_view what) {
    try {
      return validate_object_name(name, what);
    } catch (const Error& e) {
      throw Error(e.code(), "CSV line " + std::to_string(line) + ": column " +
                                std::to_string(column.column) + ": " + e.what());
    }
  };
  for (const CsvColumn& column : columns) {
    if (!column.task.empty()) {
      TaskChange task;
      task.object = named(1, column, column.object, "object name");
      task.task = named(column.task_line, column, column.task, "task");
      task.match = WriteMatch::kSameSpelling;
      // A task of an object neither in the file nor stored is the file's mistake: 400 here.
      task.origin = "CSV line 1: column " + std::to_string(column.column);
      task.distribution = validate_grasp_values(
          column.values, "column '" + column.object + "', task '" + column.task + "'");
      tasks.push_back(std::move(task));
      continue;
    }
    ObjectChange change;
    change.name = named(1, column, column.object, "object name");
    // The paper's files say "Mug" where the seed says "mug", and import as they are; a column
    // that is another object's alias would overwrite that object, and is refused.
    change.match = WriteMatch::kSameSpelling;
    change.distribution = validate_grasp_values(column.values, "column '" + column.object + "'");
    changes.push_back(std::move(change));
  }
  AffordanceRepository::ImportOptions options;
  options.replace_all = replace_all;
  options.replace_tasks = is_task_layout(csv);
  options.precondition = precondition;
  repository_.import_all(changes, tasks, options);
  return {changes.size(), tasks.size(), columns.front().values.size(), repository_.revision()};
}

std::string AffordanceService::export_csv(AffordanceKind kind, bool with_tasks) const {
  return with_tasks ? format_task_affordance_csv(repository_.list(), kind)
                    : format_affordance_csv(repository_.list(), kind);
}

std::pair<ObjectAffordance, TaskAffordance> AffordanceService::get_task(
    std::string_view object_name, std::string_view task) const {
  ObjectAffordance object = get(object_name);
  check_name(task, "task");
  const TaskAffordance* found = find_task(object, task);
  if (!found) {
    throw Error(ErrorCode::kNotFound, "'" + object.name + "' has no task named '" +
                                          std::string(task) + "' (" + task_names(object) + ")");
  }
  TaskAffordance copy = *found;
  return {std::move(object), std::move(copy)};
}

TaskWriteResult AffordanceService::put_task(const TaskEdit& edit,
                                            const Precondition& precondition) {
  TaskChange change;
  change.object = validate_object_name(edit.object);
  change.task = validate_task_name(edit.task);
  change.precondition = precondition;
  if (edit.counts) change.counts = validate_grasp_values(*edit.counts, "counts");
  if (edit.distribution) {
    change.distribution.emplace();
    if (*edit.distribution)
      *change.distribution = validate_grasp_values(**edit.distribution, "affordance");
  }
  // A new task must say what it affords; an existing one may have its distribution cleared.
  change.create_if_missing =
      (change.counts && !change.counts->empty()) || (change.distribution && *change.distribution);
  if (!change.create_if_missing && !change.counts && !change.distribution) {
    throw Error(ErrorCode::kInvalidInput, "nothing to change: send \"counts\" or \"affordance\"");
  }
  return repository_.apply_task(change);
}

TaskWriteResult AffordanceService::add_task_observations(
    std::string_view object, std::string_view task, const std::vector<Observation>& observations,
    const Precondition& precondition) {
  TaskChange change;
  change.object = validate_object_name(object);
  change.task = validate_task_name(task);
  change.add_counts = validate_observations(observations);
  change.precondition = precondition;
  return repository_.apply_task(change);
}

void AffordanceService::remove_task(std::string_view object, std::string_view task,
                                    const Precondition& precondition) {
  repository_.remove_task(name_to_remove(object, "object name"), name_to_remove(task, "task"),
                          precondition);
}

}  // namespace grasp
