#include "affordance_csv.h"

#include <algorithm>
#include <cstdio>
#include <set>

#include "error.h"
#include "grasp_taxonomy.h"
#include "number_text.h"

namespace grasp {
namespace {

[[noreturn]] void fail(std::size_t line, const std::string& message) {
  throw Error(ErrorCode::kInvalidInput, "CSV line " + std::to_string(line) + ": " + message);
}

struct Record {
  std::vector<std::string> cells;
  std::size_t line = 1;  // where the record starts; a quoted cell may span several lines
};

// Splits RFC 4180 records: commas, double-quoted cells with "" escapes, LF or CRLF line ends.
std::vector<Record> split_records(std::string_view text) {
  std::vector<Record> records;
  Record record;
  std::string cell;
  bool quoted = false;
  bool cell_was_quoted = false;
  std::size_t line = 1;
  std::size_t quote_line = 1;
  for (std::size_t i = 0; i < text.size(); ++i) {
    const char c = text[i];
    if (quoted) {
      if (c == '"' && i + 1 < text.size() && text[i + 1] == '"') {
        cell.push_back('"');
        ++i;
      } else if (c == '"') {
        quoted = false;
      } else {
        if (c == '\n') ++line;
        cell.push_back(c);
      }
    } else if (c == '"') {
      if (!cell.empty() || cell_was_quoted) fail(line, "a quote inside an unquoted cell");
      quoted = cell_was_quoted = true;
      quote_line = line;
    } else if (c == ',') {
      record.cells.push_back(std::move(cell));
      cell.clear();
      cell_was_quoted = false;
    } else if (c == '\n' || c == '\r') {
      if (c == '\r' && i + 1 < text.size() && text[i + 1] == '\n') ++i;
      record.cells.push_back(std::move(cell));
      records.push_back(std::move(record));
      record = Record{};
      cell.clear();
      cell_was_quoted = false;
      record.line = ++line;
    } else {
      if (cell_was_quoted) fail(line, "text after a closing quote");
      cell.push_back(c);
    }
  }
  if (quoted) fail(quote_line, "a quoted cell is not closed");
  if (!cell.empty() || !record.cells.empty() || cell_was_quoted) {
    record.cells.push_back(std::move(cell));
    records.push_back(std::move(record));
  }
  return records;
}

std::string trim(const std::string& s) {
  const auto first = s.find_first_not_of(" \t");
  if (first == std::string::npos) return "";
  return s.substr(first, s.find_last_not_of(" \t") - first + 1);
}

bool blank(const Record& record) {
  for (const auto& cell : record.cells) {
    if (!trim(cell).empty()) return false;
  }
  return true;
}

double parse_number(const std::string& cell, std::size_t line, std::size_t column) {
  const std::string text = trim(cell);
  const auto where = [&] { return "column " + std::to_string(column) + ": "; };
  if (text.empty()) fail(line, where() + "an empty cell (write 0 for a grasp never seen)");
  const std::optional<double> value = finite_number(text);
  if (!value) fail(line, where() + "'" + text + "' is not a finite number");
  if (*value < 0.0) fail(line, where() + "'" + text + "' is negative");
  return *value;
}

// A spreadsheet runs a cell that starts with one of these as a formula (OWASP, CSV injection).
bool starts_formula(std::string_view cell) {
  return !cell.empty() && std::string_view("=+-@\t\r").find(cell.front()) != std::string_view::npos;
}

// Whether the cell is apostrophes, at least `least` of them, then a formula character.
bool apostrophes_then_formula(std::string_view cell, std::size_t least) {
  const std::size_t quotes = std::min(cell.find_first_not_of('\''), cell.size());
  return quotes >= least && starts_formula(cell.substr(quotes));
}

// One more leading apostrophe before a formula character, so "=x" exports as "'=x"; a name that
// already starts with apostrophes before one gets one more too, so that the import's removal of
// one gives every name back.
std::string guard_formula(const std::string& cell) {
  return apostrophes_then_formula(cell, 0) ? "'" + cell : cell;
}

std::string unguard_formula(const std::string& cell) {
  return apostrophes_then_formula(cell, 1) ? cell.substr(1) : cell;
}

std::string quote_if_needed(const std::string& cell) {
  if (cell.find_first_of(",\"\r\n") == std::string::npos) return cell;
  std::string out = "\"";
  for (char c : cell) {
    if (c == '"') out.push_back('"');
    out.push_back(c);
  }
  return out + "\"";
}

std::string format_number(double value) {
  char buffer[32];
  std::snprintf(buffer, sizeof buffer, "%.8g", value);
  return buffer;
}

// Both layouts: with_tasks adds the "task" row and a column per task.
std::string format_columns(const std::vector<ObjectAffordance>& objects, AffordanceKind kind,
                           bool with_tasks);

// The task layout's second row; "task" is no grasp type's name, so the layouts cannot be mixed
// up.
bool has_task_row(const std::vector<Record>& records) {
  return records.size() > 1 && !records[1].cells.empty() &&
         name_key(trim(records[1].cells[0])) == "task";
}

std::string_view without_bom(std::string_view text) {
  if (text.substr(0, 3) == "\xEF\xBB\xBF") text.remove_prefix(3);
  return text;
}

}  // namespace

bool is_task_layout(std::string_view text) {
  return has_task_row(split_records(without_bom(text)));
}

std::vector<CsvColumn> parse_affordance_csv(std::string_view text) {
  text = without_bom(text);
  auto records = split_records(text);
  while (!records.empty() && blank(records.back())) records.pop_back();
  if (records.empty()) fail(1, "the file is empty");

  const auto& header = records[0].cells;
  if (header.size() < 2) fail(1, "the header needs an empty cell, then one object name per column");
  const bool tasks = has_task_row(records);
  if (tasks && records[1].cells.size() != header.size()) {
    fail(records[1].line, "has " + std::to_string(records[1].cells.size()) +
                              " cells, the header has " + std::to_string(header.size()));
  }
  std::vector<CsvColumn> columns;
  std::set<std::string> seen_objects;
  for (std::size_t c = 1; c < header.size(); ++c) {
    const std::string name = unguard_formula(trim(header[c]));
    if (name_key(name).empty()) fail(1, "column " + std::to_string(c + 1) + " has no object name");
    const std::string task = tasks ? unguard_formula(trim(records[1].cells[c])) : "";
    if (!task.empty() && name_key(task).empty()) {
      fail(records[1].line, "column " + std::to_string(c + 1) + ": task '" + task +
                                "' is only spaces and punctuation");
    }
    if (!seen_objects.insert(name_key(name) + "\n" + name_key(task)).second) {
      fail(1, "object '" + name + "'" + (task.empty() ? "" : " with task '" + task + "'") +
                  " appears twice");
    }
    columns.push_back({name, {}, task, c + 1, tasks ? records[1].line : 0});
  }
  const std::size_t first_row = tasks ? 2 : 1;
  if (records.size() <= first_row) fail(first_row + 1, "no grasp rows after the header");

  std::set<std::string> seen_grasps;
  for (std::size_t r = first_row; r < records.size(); ++r) {
    const auto& record = records[r].cells;
    const std::size_t line = records[r].line;
    if (blank(records[r])) fail(line, "an empty row");
    if (record.size() != header.size()) {
      fail(line, "has " + std::to_string(record.size()) + " cells, the header has " +
                     std::to_string(header.size()));
    }
    const std::string grasp = trim(record[0]);
    const GraspType* type = find_grasp_type(grasp);
    if (type == nullptr) fail(line, "unknown grasp type '" + grasp + "'");
    if (!seen_grasps.insert(std::string(type->id)).second) {
      fail(line, "grasp type '" + grasp + "' appears twice");
    }
    for (std::size_t c = 1; c < record.size(); ++c) {
      columns[c - 1].values.emplace_back(grasp, parse_number(record[c], line, c + 1));
    }
  }
  for (const auto& column : columns) {
    double sum = 0.0;
    for (const auto& [grasp, value] : column.values) sum += value;
    if (!(sum > 0.0)) {
      fail(1, "object '" + column.object + "'" +
                  (column.task.empty() ? "" : " with task '" + column.task + "'") +
                  " has only zeros");
    }
  }
  return columns;
}

std::string format_affordance_csv(const std::vector<ObjectAffordance>& objects,
                                  AffordanceKind kind) {
  return format_columns(objects, kind, false);
}

std::string format_task_affordance_csv(const std::vector<ObjectAffordance>& objects,
                                       AffordanceKind kind) {
  return format_columns(objects, kind, true);
}

namespace {

std::string format_columns(const std::vector<ObjectAffordance>& objects, AffordanceKind kind,
                           bool with_tasks) {
  std::vector<GraspDistribution> affordances;
  std::set<std::string> used;
  std::string out = with_tasks ? "object" : "";
  std::string task_row = "task";
  const auto add = [&](const std::string& object, const std::string& task,
                       GraspDistribution affordance) {
    if (affordance.empty()) return;  // nothing observed yet: a column of zeros would not import
    for (const auto& [grasp, p] : affordance) used.insert(grasp);
    affordances.push_back(std::move(affordance));
    out += "," + quote_if_needed(guard_formula(object));
    task_row += "," + quote_if_needed(guard_formula(task));
  };
  for (const auto& object : objects) {
    add(object.name, "", affordance_of(object, kind));
    if (!with_tasks) continue;
    for (const TaskAffordance& task : object.tasks) {
      add(object.name, task.name, affordance_of(task, kind));
    }
  }
  out += "\n";
  if (with_tasks) out += task_row + "\n";
  // Rows in taxonomy order, so exports of the same data are identical.
  for (const auto& type : grasp_taxonomy()) {
    const std::string id(type.id);
    if (used.count(id) == 0) continue;
    out += id;
    for (const auto& affordance : affordances) {
      auto it = affordance.find(id);
      out += "," + format_number(it == affordance.end() ? 0.0 : it->second);
    }
    out += "\n";
  }
  return out;
}

}  // namespace

}  // namespace grasp
