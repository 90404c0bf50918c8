#pragma once

#include <string>
#include <vector>

namespace grasp {

// A named value on a log line; `number` writes it unquoted in JSON.
struct LogField {
  std::string key;
  std::string value;
  bool number = false;
};

enum class LogFormat {
  kText,  // 2026-12-13T04:52:17.123Z info message key=value ...
  kJson,  // {"time":"...","level":"info","message":"...","key":"value",...}, one per line
};

enum class LogLevel { kInfo, kWarning, kError };

// "info", "warning", "error": the word each line carries.
const char* to_string(LogLevel level);

// For every line from now on; text until set.
void set_log_format(LogFormat format);

// One line to stderr: UTC time, level, message, fields. Safe from any thread.
void log_event(LogLevel level, const std::string& message,
               const std::vector<LogField>& fields = {});

// `text` as the inside of a JSON string (quotes, backslashes and control characters escaped).
std::string json_escape(const std::string& text);

}  // namespace grasp
