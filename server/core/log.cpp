#include "log.h"

#include <atomic>
#include <cstdio>
#include <mutex>

#include "utc_time.h"

namespace grasp {
namespace {

std::atomic<LogFormat> log_format{LogFormat::kText};

// The length of the well-formed UTF-8 sequence starting at text[i], or 0.
std::size_t utf8_length(const std::string& text, std::size_t i) {
  const auto byte = static_cast<unsigned char>(text[i]);
  const std::size_t length = byte >= 0xF0 && byte <= 0xF4   ? 4
                             : byte >= 0xE0                 ? 3
                             : byte >= 0xC2 && byte <= 0xDF ? 2
                                                            : 0;
  if (length == 0 || i + length > text.size()) return 0;
  for (std::size_t k = 1; k < length; ++k) {
    if ((static_cast<unsigned char>(text[i + k]) & 0xC0) != 0x80) return 0;
  }
  return length;
}

// Control bytes escaped (\r, \n, \t, else \xNN), bytes that are not UTF-8 as \xNN too, and
// backslashes doubled: a client's CR/LF in a path or header cannot end the line and start a
// forged one, and the line stays text a terminal or a log shipper reads.
std::string text_escape(const std::string& text) {
  std::string out;
  out.reserve(text.size());
  for (std::size_t i = 0; i < text.size(); ++i) {
    const char ch = text[i];
    const auto byte = static_cast<unsigned char>(ch);
    if (byte >= 0x80) {
      if (const std::size_t length = utf8_length(text, i); length > 0) {
        out.append(text, i, length);
        i += length - 1;
      } else {
        char escaped[8];
        std::snprintf(escaped, sizeof escaped, "\\x%02x", byte);
        out += escaped;
      }
    } else if (ch == '\\') {
      out += "\\\\";
    } else if (ch == '\r') {
      out += "\\r";
    } else if (ch == '\n') {
      out += "\\n";
    } else if (ch == '\t') {
      out += "\\t";
    } else if (byte < 0x20 || byte == 0x7F) {
      char escaped[8];
      std::snprintf(escaped, sizeof escaped, "\\x%02x", byte);
      out += escaped;
    } else {
      out += ch;
    }
  }
  return out;
}

std::string text_line(const std::string& time, const std::string& level, const std::string& message,
                      const std::vector<LogField>& fields) {
  std::string line = time + " " + text_escape(level) + " " + text_escape(message);
  for (const LogField& f : fields) line += " " + text_escape(f.key) + "=" + text_escape(f.value);
  return line;
}

std::string json_line(const std::string& time, const std::string& level, const std::string& message,
                      const std::vector<LogField>& fields) {
  std::string line = "{\"time\":\"" + time + "\",\"level\":\"" + json_escape(level) +
                     "\",\"message\":\"" + json_escape(message) + "\"";
  for (const LogField& f : fields) {
    line += ",\"" + json_escape(f.key) + "\":";
    line += f.number ? f.value : "\"" + json_escape(f.value) + "\"";
  }
  return line + "}";
}

}  // namespace

void set_log_format(LogFormat format) { log_format = format; }

std::string json_escape(const std::string& text) {
  std::string out;
  out.reserve(text.size());
  for (std::size_t i = 0; i < text.size(); ++i) {
    const char ch = text[i];
    const auto byte = static_cast<unsigned char>(ch);
    if (byte >= 0x80) {
      // A log line stays valid JSON whatever bytes a client put in a path.
      const std::size_t length = utf8_length(text, i);
      if (length == 0) {
        out += "\\ufffd";
      } else {
        out.append(text, i, length);
        i += length - 1;
      }
    } else if (ch == '"' || ch == '\\') {
      out += '\\';
      out += ch;
    } else if (ch == '\n') {
      out += "\\n";
    } else if (byte < 0x20) {
      char escaped[8];
      std::snprintf(escaped, sizeof escaped, "\\u%04x", byte);
      out += escaped;
    } else {
      out += ch;
    }
  }
  return out;
}

const char* to_string(LogLevel level) {
  switch (level) {
    case LogLevel::kInfo:
      return "info";
    case LogLevel::kWarning:
      return "warning";
    case LogLevel::kError:
      break;
  }
  return "error";
}

void log_event(LogLevel severity, const std::string& message, const std::vector<LogField>& fields) {
  static std::mutex mutex;
  const std::string level = to_string(severity);
  const std::string time = utc_now(TimePrecision::kMilliseconds);
  std::string line = log_format == LogFormat::kJson ? json_line(time, level, message, fields)
                                                    : text_line(time, level, message, fields);
  line += '\n';
  // One write of the whole line (stderr is unbuffered), without printf's formatting pass.
  std::lock_guard<std::mutex> lock(mutex);
  std::fwrite(line.data(), 1, line.size(), stderr);
}

}  // namespace grasp
