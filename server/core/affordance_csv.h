#pragma once

#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "affordance.h"

namespace grasp {

// Grasp names exactly as a client wrote them, with their values; validated by the service.
using NamedValues = std::vector<std::pair<std::string, double>>;

struct CsvColumn {
  std::string object;
  NamedValues values;         // one per grasp row
  std::string task;           // the task layout's: empty for the object's own affordance
  std::size_t column = 0;     // where it is in the file, 1-based (the grasp names are column 1)
  std::size_t task_line = 0;  // the task row's line (a quoted cell may span lines); 0: none
};

// Parses the reference implementation's layout: a header row of an empty cell then object names,
// then one row per grasp type name with one number per object. Accepts a UTF-8 BOM, CRLF, quoted
// cells and a trailing newline. Throws invalid_input naming the line and column of a problem.
// The task layout is the same with a second row whose first cell is "task": under each object
// its task, empty for the object's own affordance ("mug,mug" over ",drink"); an object may then
// have several columns, one (object, task) pair only one.
std::vector<CsvColumn> parse_affordance_csv(std::string_view text);
// Whether `text` is in the task layout (its second row's first cell is "task"); parse it first.
bool is_task_layout(std::string_view text);

// The same layout: one column per object, one row per grasp id that any object uses.
std::string format_affordance_csv(const std::vector<ObjectAffordance>& objects,
                                  AffordanceKind kind);
// The task layout: each object's own column, then one per task, the "task" row under them.
std::string format_task_affordance_csv(const std::vector<ObjectAffordance>& objects,
                                       AffordanceKind kind);

}  // namespace grasp
