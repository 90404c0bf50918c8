#include "config.h"

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <cstdlib>
#include <optional>
#include <string_view>
#include <thread>
#include <utility>
#include <vector>

#include "error.h"
#include "number_text.h"

namespace grasp {
namespace {

[[noreturn]] void bad(const std::string& message) {
  throw Error(ErrorCode::kInvalidInput, message);
}

std::size_t to_count(const std::string& flag, const std::string& text, std::size_t lo,
                     std::size_t hi) {
  char* end = nullptr;
  errno = 0;
  const unsigned long long value = std::strtoull(text.c_str(), &end, 10);
  if (text.empty() || text[0] == '-' || end != text.c_str() + text.size() || errno != 0 ||
      value < lo || value > hi) {
    bad(flag + " must be a whole number from " + std::to_string(lo) + " to " + std::to_string(hi) +
        ", not '" + text + "'");
  }
  return static_cast<std::size_t>(value);
}

double to_fraction(const std::string& flag, const std::string& text) {
  const std::optional<double> value = finite_number(text);
  if (!value || *value < 0.0 || *value > 1.0) {
    bad(flag + " must be a number from 0 to 1, not '" + text + "'");
  }
  return *value;
}

// "HOST[:PORT]": letters, digits, dots and dashes, and a port from 1 to 65535.
std::string image_host(const std::string& flag, const std::string& entry) {
  const auto colon = entry.rfind(':');
  const std::string host = entry.substr(0, colon);
  bool valid = !host.empty();
  for (char ch : host) {
    valid = valid && (std::isalnum(static_cast<unsigned char>(ch)) || ch == '.' || ch == '-');
  }
  if (!valid) bad(flag + " takes HOST or HOST:PORT (no scheme, no path), not '" + entry + "'");
  if (colon != std::string::npos) to_count(flag + " port", entry.substr(colon + 1), 1, 65535);
  return entry;
}

LogFormat to_log_format(const std::string& flag, const std::string& text) {
  if (text == "text") return LogFormat::kText;
  if (text == "json") return LogFormat::kJson;
  bad(flag + " must be text or json, not '" + text + "'");
}

AffordanceKind to_affordance_kind(const std::string& flag, const std::string& text) {
  if (auto kind = parse_affordance_kind(text)) return *kind;
  bad(flag + " must be varied or uniform, not '" + text + "'");
}

void add_image_hosts(Config& c, const std::string& flag, const std::string& list) {
  std::size_t start = 0;
  for (std::size_t comma = 0; comma != std::string::npos; start = comma + 1) {
    comma = list.find(',', start);
    const std::string entry = list.substr(start, comma - start);
    if (!entry.empty()) c.label_studio_image_hosts.push_back(image_host(flag, entry));
  }
}

// Who reads a flag: the server, from the command line and its GRASP_ variable (kServe) or the
// command line only (kServeNoVariable), or a one-shot command (kOneShot: described with the
// commands in --help, not in the flag list).
enum class Scope { kServe, kServeNoVariable, kOneShot };

// One row per flag: what the parser accepts, what --help prints and README's Flags table shows.
struct FlagSpec {
  std::string_view name;     // without the dashes
  std::string_view metavar;  // empty: a switch, which takes no value
  Scope scope;
  std::string_view default_value;  // shown as code; empty when there is none to show
  std::string_view default_note;   // shown instead, in words ("the number of cores")
  std::string_view help;           // --help's line
  std::string_view meaning;        // README's cell, Markdown
  void (*set)(Config&, const std::string& flag, const std::string& value);
  // A list's flag, which may be given again to add to it: empties the list, which the flag's
  // first appearance on the command line does (the command line replaces the variable's list).
  void (*clear)(Config&) = nullptr;
  // A whole number's flag (most > 0): the value is checked to lie from least to most before set()
  // reads it (whole()), and --help and README show the bounds.
  std::size_t least = 0;
  std::size_t most = 0;
};

// A count flag's value, checked already against its bounds by set_flag.
std::size_t whole(const std::string& text) {
  return static_cast<std::size_t>(std::strtoull(text.c_str(), nullptr, 10));
}

void set_flag(Config& c, const FlagSpec& spec, const std::string& flag, const std::string& value) {
  if (spec.most > 0) to_count(flag, value, spec.least, spec.most);
  spec.set(c, flag, value);
}

const FlagSpec kFlags[] = {
    {"host", "ADDR", Scope::kServe, "127.0.0.1", "", "listen address", "listen address",
     [](Config& c, const std::string& /*flag*/, const std::string& v) { c.host = v; }},
    {"port", "N", Scope::kServe, "8080", "", "listen port, 0 = any",
     "listen port (0 picks a free one)",
     [](Config& c, const std::string& /*flag*/, const std::string& v) {
       c.port = static_cast<int>(whole(v));
     },
     nullptr, 0, 65535},
    {"db", "LOCATION", Scope::kServe, "data/affordances.db", "",
     "SQLite file, or postgresql:// URL; created and seeded when new",
     "SQLite file, or a `postgresql://` URL that replicas share; created, migrated and seeded "
     "when new; a file is checked at open (see below)",
     [](Config& c, const std::string& /*flag*/, const std::string& v) { c.db = v; }},
    {"models", "DIR", Scope::kServe, "build/models/default", "", "model directory with model.json",
     "model directory with `model.json`",
     [](Config& c, const std::string& /*flag*/, const std::string& v) { c.models = v; }},
    {"threads", "N", Scope::kServe, "", "the number of cores",
     "inference workers, each with its own copy of the networks",
     "inference workers, each running one image at a time on its own copy of the networks (see "
     "[Under load](#under-load))",
     [](Config& c, const std::string& /*flag*/, const std::string& v) { c.threads = whole(v); },
     nullptr, 1, 256},
    {"queue", "N", Scope::kServe, "32", "",
     "images that may wait for a worker; past that, 503 with Retry-After",
     "images that may wait for a worker; past that, recognitions are answered 503 with "
     "`Retry-After` at once",
     [](Config& c, const std::string& /*flag*/, const std::string& v) { c.queue = whole(v); },
     nullptr, 0, 4096},
    {"log-format", "F", Scope::kServe, "text", "", "text, or json (one object per line)",
     "`text`, or `json`: one JSON object per line on stderr",
     [](Config& c, const std::string& f, const std::string& v) {
       c.log_format = to_log_format(f, v);
     }},
    {"opencv-threads", "N", Scope::kServe, "0", "",
     "OpenCV's threads inside each forward pass; 0 = cores / --threads when serving, else one per "
     "core",
     "OpenCV's threads inside each forward pass, for the whole process. 0: cores / `--threads` "
     "when serving (1 with the default one worker per core, so the workers never oversubscribe the "
     "cores), OpenCV's default of one per core for the one-off commands. See [Under "
     "load](#under-load) for the latency trade",
     [](Config& c, const std::string& /*flag*/, const std::string& v) {
       c.opencv_threads = whole(v);
     },
     nullptr, 0, 256},
    {"max-body-mb", "N", Scope::kServe, "32", "", "largest request body in MiB",
     "largest request body in MiB; over it, 413 naming this flag",
     [](Config& c, const std::string& /*flag*/, const std::string& v) { c.max_body_mb = whole(v); },
     nullptr, 1, 4096},
    {"max-image-pixels", "N", Scope::kServe, "40000000", "",
     "most pixels per request: width x height summed over its images (a video's: each frame)",
     "most pixels per request: width × height summed over a batch's images (one image has it all; "
     "a video's frames and `frame` parts each); "
     "refused from the headers, before decoding or queueing (413). Whatever it is, no side may "
     "exceed 32766 pixels",
     [](Config& c, const std::string& /*flag*/, const std::string& v) {
       c.max_image_pixels = whole(v);
     },
     nullptr, 1, 1'000'000'000},
    {"max-video-seconds", "N", Scope::kServe, "120", "", "longest video to recognize, in seconds",
     "longest video `/v1/recognize/video` takes (or frame sequence, at its `frames_fps`); refused "
     "with 413 from the container's header when it declares more, else as the frames decode",
     [](Config& c, const std::string& /*flag*/, const std::string& v) {
       c.max_video_seconds = whole(v);
     },
     nullptr, 1, 86400},
    {"max-video-frames", "N", Scope::kServe, "3600", "",
     "most frames analysed in one video, after sampling",
     "most frames one video request analyses, after sampling (`fps`); over it, 413 saying to "
     "sample fewer. Each frame also stays under `--max-image-pixels`",
     [](Config& c, const std::string& /*flag*/, const std::string& v) {
       c.max_video_frames = whole(v);
     },
     nullptr, 1, 1'000'000},
    {"static", "DIR", Scope::kServe, "static", "", "web page folder served at /",
     "the web page, served at `/`",
     [](Config& c, const std::string& /*flag*/, const std::string& v) { c.static_dir = v; }},
    {"api-key", "KEY", Scope::kServe, "", "none",
     "admin key: require \"Authorization: Bearer KEY\" on writes",
     "the admin key: every write needs `Authorization: Bearer KEY` (else 401); reads stay open "
     "unless `--read-key` is set",
     [](Config& c, const std::string& /*flag*/, const std::string& v) { c.api_key = v; }},
    {"read-key", "KEY", Scope::kServe, "", "none",
     "require this key (or the admin key) on reads; /health stays open; needs --api-key",
     "every read (GET routes, recognize, evaluate, `/metrics`) needs the read key or the admin key "
     "(else 401); the read key cannot write; `/health` and the web page's static files stay open; "
     "needs `--api-key`",
     [](Config& c, const std::string& /*flag*/, const std::string& v) { c.read_key = v; }},
    {"cors-origin", "ORIGIN", Scope::kServe, "", "none (CORS off)",
     "allow this browser origin (repeatable, or a comma list; \"*\" for any); without one, CORS "
     "is off",
     "allow this browser origin (repeatable, or a comma list; `*` for any): a matching `Origin` "
     "gets `Access-Control-Allow-Origin`, and a preflight `OPTIONS` is answered 204 without a "
     "key; every answer then says `Vary: Origin`",
     [](Config& c, const std::string& /*flag*/, const std::string& v) {
       c.cors_origins.push_back(v);
     },
     [](Config& c) { c.cors_origins.clear(); }},
    {"drain-seconds", "N", Scope::kServe, "10", "",
     "on SIGTERM, how long in-flight requests may finish while new ones get 503",
     "on SIGTERM/SIGINT, how long requests in flight may take to finish while new ones (and "
     "`/health`) get 503; connections with no request in progress are closed at once",
     [](Config& c, const std::string& /*flag*/, const std::string& v) {
       c.drain_seconds = whole(v);
     },
     nullptr, 0, 3600},
    {"max-connections", "N", Scope::kServe, "1024", "",
     "connections open at once; past it the longest idle one is closed, or the new one gets 503",
     "connections open at once; past it a new one closes the longest-idle connection (else the one "
     "longest in its headers), or gets 503 when every one has a request in progress. The open-file "
     "limit is raised to fit",
     [](Config& c, const std::string& /*flag*/, const std::string& v) {
       c.max_connections = whole(v);
     },
     nullptr, 8, 1'000'000},
    {"keep-alive-seconds", "N", Scope::kServe, "15", "", "how long an idle connection stays open",
     "how long an idle keep-alive connection stays open",
     [](Config& c, const std::string& /*flag*/, const std::string& v) {
       c.keep_alive_seconds = whole(v);
     },
     nullptr, 1, 3600},
    {"request-timeout-seconds", "N", Scope::kServe, "10", "",
     "a request's headers must arrive within it, its body within it plus 1 s per 16 KiB (else 408)",
     "a request's headers must arrive within it, its body within it plus 1 s per 16 KiB; else 408 "
     "and the connection closes",
     [](Config& c, const std::string& /*flag*/, const std::string& v) {
       c.request_timeout_seconds = whole(v);
     },
     nullptr, 1, 3600},
    {"wordnet", "DIR", Scope::kServe, "/usr/share/wordnet", "",
     "WordNet 3.0 database for unknown object names", "WordNet database for unknown names",
     [](Config& c, const std::string& /*flag*/, const std::string& v) { c.wordnet = v; }},
    {"label-studio-url", "URL", Scope::kServe, "", "none",
     "Label Studio, for relative task image URLs",
     "Label Studio's base URL; relative task image URLs are fetched from it",
     [](Config& c, const std::string& /*flag*/, const std::string& v) { c.label_studio_url = v; }},
    {"label-studio-token", "T", Scope::kServe, "", "none",
     "sent to it as \"Authorization: Token T\"; a personal access token (a JWT) is exchanged at "
     "its /api/token/refresh/ and sent as \"Bearer\"",
     "sent only to that URL's origin: `Authorization: Token T`, or for a personal access token (a "
     "JWT) the access token it is exchanged for at `/api/token/refresh/`, as `Bearer`",
     [](Config& c, const std::string& /*flag*/, const std::string& v) {
       c.label_studio_token = v;
     }},
    {"label-studio-image-host", "HOST[:PORT]", Scope::kServe, "", "none",
     "another host task images may come from (repeatable, or a comma list); no other is fetched",
     "another host task images may be fetched from (presigned storage, a CDN); repeatable, or a "
     "comma list; without a port, the scheme's default one. No host but these and "
     "`--label-studio-url`'s is fetched",
     [](Config& c, const std::string& f, const std::string& v) { add_image_hosts(c, f, v); },
     [](Config& c) { c.label_studio_image_hosts.clear(); }},
    {"label-studio-object-field", "F", Scope::kServe, "object", "",
     "task data field with the object", "the task data field naming the object",
     [](Config& c, const std::string& f, const std::string& v) {
       if (v.empty()) bad(f + " must name a task data field");
       c.label_studio_object_field = v;
     }},
    {"label-studio-basic-auth", "U:P", Scope::kServe, "", "none",
     "HTTP Basic required on /ls routes", "HTTP Basic required on `/ls` routes",
     [](Config& c, const std::string& f, const std::string& v) {
       if (v.find(':') == std::string::npos) bad(f + " must be user:password");
       c.label_studio_basic_auth = v;
     }},
    {"keep-images", "", Scope::kServeNoVariable, "", "off",
     "store annotated images, not only their hashes",
     "store annotated images, not only their SHA-256",
     [](Config& c, const std::string& /*flag*/, const std::string& /*value*/) {
       c.keep_images = true;
     }},
    {"object", "NAME", Scope::kOneShot, "", "", "", "",
     [](Config& c, const std::string& /*flag*/, const std::string& v) { c.object = v; }},
    {"roi", "X,Y,W,H", Scope::kOneShot, "", "", "", "",
     [](Config& c, const std::string& /*flag*/, const std::string& v) { c.roi = v; }},
    {"affordance", "KIND", Scope::kOneShot, "", "", "", "",
     [](Config& c, const std::string& f, const std::string& v) {
       c.affordance = to_affordance_kind(f, v);
     }},
    {"smoothing", "A", Scope::kOneShot, "", "", "", "",
     [](Config& c, const std::string& f, const std::string& v) {
       c.smoothing = to_fraction(f, v);
     }},
    {"fps", "N", Scope::kOneShot, "", "", "", "",
     [](Config& c, const std::string& f, const std::string& v) {
       // As the API reads it: "all" for every frame, or frames a second over 0.
       const std::optional<double> fps = v == "all" ? 0.0 : finite_number(v);
       if (!fps || (v != "all" && !(*fps > 0.0 && *fps <= 1000.0))) {
         bad(f + " must be a number over 0, at most 1000, or \"all\", not '" + v + "'");
       }
       c.fps = *fps;
     }},
    {"layout", "L", Scope::kOneShot, "", "", "", "",
     [](Config& c, const std::string& f, const std::string& v) {
       if (v != "reference" && v != "tasks")
         bad(f + " must be reference or tasks, not '" + v + "'");
       c.task_layout = v == "tasks";
     }},
    {"replace", "", Scope::kOneShot, "", "", "", "",
     [](Config& c, const std::string& /*flag*/, const std::string& /*value*/) {
       c.replace = true;
     }},
    {"json", "", Scope::kOneShot, "", "", "", "",
     [](Config& c, const std::string& /*flag*/, const std::string& /*value*/) { c.json = true; }},
};

const FlagSpec* find_flag(std::string_view name) {
  for (const FlagSpec& spec : kFlags) {
    if (spec.name == name) return &spec;
  }
  return nullptr;
}

std::string env_name(std::string_view flag) {
  std::string name = "GRASP_";
  for (char ch : flag) name.push_back(ch == '-' ? '_' : static_cast<char>(std::toupper(ch)));
  return name;
}

struct CommandName {
  std::string_view name;
  Command command;
};

const CommandName kCommands[] = {
    {"serve", Command::kServe},
    {"recognize", Command::kRecognize},
    {"evaluate", Command::kEvaluate},
    {"import-csv", Command::kImportCsv},
    {"export-csv", Command::kExportCsv},
    {"health", Command::kHealth},
    {"help", Command::kHelp},
    {"version", Command::kVersion},
};

Command to_command(const std::string& text) {
  for (const CommandName& entry : kCommands) {
    if (entry.name == text) return entry.command;
  }
  bad("unknown command '" + text + "' (see --help)");
}

std::string_view command_name(Command command) {
  for (const CommandName& entry : kCommands) {
    if (entry.command == command) return entry.name;
  }
  return "serve";
}

// Whether `command` reads the one-shot flag `flag`, as --help lists them.
bool reads_flag(Command command, std::string_view flag) {
  if (flag == "replace") return command == Command::kImportCsv;
  if (flag == "layout") return command == Command::kExportCsv;
  if (flag == "json") return command == Command::kRecognize || command == Command::kEvaluate;
  if (flag == "affordance") {
    return command == Command::kRecognize || command == Command::kEvaluate ||
           command == Command::kExportCsv;
  }
  return command == Command::kRecognize;  // object, roi, smoothing, fps
}

// A one-shot flag given to a command that does not read it is refused, not ignored: `health
// --replace` or `serve --object mug` would otherwise look as if they did something.
void check_flag_is_read(Command command, const FlagSpec& spec) {
  if (spec.scope != Scope::kOneShot || command == Command::kHelp || command == Command::kVersion ||
      reads_flag(command, spec.name)) {
    return;
  }
  std::string readers;
  for (const CommandName& entry : kCommands) {
    if (!reads_flag(entry.command, spec.name)) continue;
    readers += std::string(readers.empty() ? "" : ", ") + std::string(entry.name);
  }
  bad("--" + std::string(spec.name) + " is a flag of " + readers + ", not of " +
      std::string(command_name(command)) + " (see --help)");
}

// Checks the arguments each command takes.
void check_arguments(const Config& c) {
  const std::size_t files = c.files.size();
  switch (c.command) {
    case Command::kRecognize:
      if (files != 1) bad("recognize takes one IMAGE or VIDEO file");
      break;
    case Command::kEvaluate:
      if (files != 1) bad("evaluate takes one labelled folder DIR");
      break;
    case Command::kImportCsv:
      if (files != 1) bad("import-csv takes one CSV file");
      break;
    case Command::kExportCsv:
      if (files > 1) bad("export-csv takes at most one output file");
      break;
    case Command::kServe:
    case Command::kHealth:
      if (files != 0) bad("unexpected argument '" + c.files[0] + "'");
      break;
    case Command::kHelp:
    case Command::kVersion:
      break;
  }
}

}  // namespace

Config parse_config(const std::vector<std::string>& args,
                    const std::function<const char*(const char*)>& getenv) {
  Config c;
  // A variable's bad value is held back until the command line is read: a flag given there
  // replaces it, so `GRASP_PORT=http grasp-server --port 9000` serves on 9000.
  std::vector<std::pair<const FlagSpec*, std::string>> variable_errors;
  for (const FlagSpec& spec : kFlags) {
    if (spec.scope != Scope::kServe) continue;
    const std::string variable = env_name(spec.name);
    if (const char* value = getenv(variable.c_str())) {
      try {
        set_flag(c, spec, "--" + std::string(spec.name), value);
      } catch (const Error& e) {
        variable_errors.emplace_back(&spec, variable + ": " + e.what());
      }
    }
  }
  std::size_t i = 0;
  std::optional<Command> named;  // the command word, when one is given
  if (!args.empty() && args[0].rfind("-", 0) != 0) c.command = *(named = to_command(args[i++]));
  std::vector<const FlagSpec*> given;
  bool options_ended = false;  // after "--", every argument is a file, "-x.jpg" too
  for (; i < args.size(); ++i) {
    const std::string& arg = args[i];
    if (options_ended) {
      c.files.push_back(arg);
      continue;
    }
    if (arg == "--") {
      options_ended = true;
      continue;
    }
    if (arg == "-h" || arg == "--help") {
      c.command = Command::kHelp;
      continue;
    }
    if (arg == "--version") {
      c.command = Command::kVersion;
      continue;
    }
    if (arg.rfind("--", 0) != 0) {
      c.files.push_back(arg);
      continue;
    }
    std::string name = arg.substr(2);
    std::optional<std::string> value;
    if (const auto eq = name.find('='); eq != std::string::npos) {
      value = name.substr(eq + 1);
      name.erase(eq);
    }
    const FlagSpec* spec = find_flag(name);
    if (!spec) bad("unknown flag " + arg + " (see --help)");
    const std::string flag = "--" + name;
    // Which of two values was meant cannot be told; only a list's flag adds one more each time.
    // A list given on the command line replaces its variable's, as any flag beats its variable:
    // "--cors-origin https://app.example" must not leave GRASP_CORS_ORIGIN='*' standing.
    const bool again = std::find(given.begin(), given.end(), spec) != given.end();
    if (again && !spec->clear) bad(flag + " is given twice; give it once");
    if (!again && spec->clear) spec->clear(c);
    if (spec->metavar.empty()) {
      if (value) bad(flag + " takes no value");
    } else if (!value) {
      if (i + 1 >= args.size()) bad(arg + " needs a value");
      // "--object --replace" forgot the object: the next flag is no value (write --object=--x).
      if (args[i + 1].rfind("--", 0) == 0) {
        bad(arg + " needs a value, not the flag " + args[i + 1] + " (write " + arg + "=VALUE)");
      }
      value = args[++i];
    }
    set_flag(c, *spec, flag, value.value_or(""));
    given.push_back(spec);
  }
  // Help and the version read no variable: a bad one must not hide how to set it right.
  const bool serving_nothing = c.command == Command::kHelp || c.command == Command::kVersion;
  for (const auto& [spec, message] : variable_errors) {
    if (!serving_nothing && std::find(given.begin(), given.end(), spec) == given.end())
      bad(message);
  }
  for (const FlagSpec* spec : given) check_flag_is_read(c.command, *spec);
  // `help junk` and `version 2` are mistakes; --help anywhere else asks for the usage.
  if (named && (*named == Command::kHelp || *named == Command::kVersion) && !c.files.empty()) {
    bad(std::string(command_name(*named)) + " takes no arguments, not '" + c.files[0] + "'");
  }
  check_arguments(c);
  // Only a server has keys to check: help, version and the one-shot commands ignore them.
  if (c.command == Command::kServe && !c.read_key.empty() && c.api_key.empty()) {
    const bool on_command_line = std::any_of(given.begin(), given.end(), [](const FlagSpec* spec) {
      return std::string_view(spec->name) == "read-key";
    });
    bad(std::string(on_command_line ? "--read-key" : "GRASP_READ_KEY (--read-key)") +
        " needs --api-key too: with reads closed, writes must not stay open");
  }
  const std::size_t cores = std::max(1u, std::thread::hardware_concurrency());
  if (c.threads == 0) c.threads = cores;
  // A server's workers share the cores: each forward on cores / workers threads, so that a busy
  // server never runs more threads than cores. A one-off command's single image gets them all.
  if (c.opencv_threads == 0 && c.command == Command::kServe)
    c.opencv_threads = std::max<std::size_t>(1, cores / c.threads);
  return c;
}

namespace {

// "; from 1 to 256" for a count flag, else nothing.
std::string bounds(const FlagSpec& spec) {
  if (spec.most == 0) return "";
  return "; from " + std::to_string(spec.least) + " to " + std::to_string(spec.most);
}

std::string bracketed_default(const FlagSpec& spec) {
  if (!spec.default_value.empty()) return " [" + std::string(spec.default_value) + "]";
  if (spec.default_note.empty() || spec.default_note.rfind("none", 0) == 0 ||
      spec.default_note == "off")
    return "";
  return " [" + std::string(spec.default_note) + "]";
}

// "  --flag METAVAR   GRASP_FLAG   help [default]", the help wrapped at 100 columns under its
// column; a flag or variable too long for its column pushes what follows to the next line.
void append_flag_help(std::string& out, const FlagSpec& spec) {
  constexpr std::size_t kVariableColumn = 26, kHelpColumn = 50, kWidth = 100;
  std::string line = "  --" + std::string(spec.name);
  if (!spec.metavar.empty()) line += " " + std::string(spec.metavar);
  const auto pad_to = [&](std::size_t column) {
    if (line.size() + 1 > column) {
      out += line + "\n";
      line.clear();
    }
    line.resize(column, ' ');
  };
  if (spec.scope == Scope::kServe) {
    pad_to(kVariableColumn);
    line += env_name(spec.name);
  }
  pad_to(kHelpColumn);
  std::string words = std::string(spec.help) + bounds(spec) + bracketed_default(spec);
  std::size_t start = 0;
  bool first = true;
  while (start < words.size()) {
    std::size_t end = words.size();
    if (kHelpColumn + (end - start) > kWidth) {
      end = words.rfind(' ', start + (kWidth - kHelpColumn));
      if (end == std::string::npos || end <= start) end = words.find(' ', start);
      if (end == std::string::npos) end = words.size();
    }
    if (!first) line.assign(kHelpColumn, ' ');
    line += words.substr(start, end - start);
    out += line + "\n";
    first = false;
    start = end + 1;
  }
}

}  // namespace

std::string usage() {
  std::string out = R"(grasp-server: grasp-type recognition leveraging object affordance

usage:
  grasp-server [serve] [flags]                 run the HTTP server
  grasp-server recognize IMAGE [--object NAME] [--roi x,y,w,h] [--affordance varied|uniform]
                         [--smoothing A]       print the recognition JSON for one image
  grasp-server recognize VIDEO [--object NAME] [--fps N|all] [--roi ...] [--affordance ...]
                         [--smoothing A] [--json]
                                               print a video's grasp segments, one a line
                                               (with --json, the API's JSON)
  grasp-server evaluate DIR [--affordance varied|uniform] [--json]
                                               the paper's Table I on a labelled folder:
                                               DIR/labels.csv (image,object,grasp), or
                                               DIR/<grasp>/<image> with DIR/objects.csv
  grasp-server import-csv FILE [--replace]     import affordances (the reference CSV layout,
                                               or the task layout the export writes)
  grasp-server export-csv [FILE] [--affordance varied|uniform] [--layout reference|tasks]
                                               write affordances as CSV (stdout without FILE);
                                               --layout tasks adds each object's tasks
  grasp-server health [--host ADDR] [--port N] exit 0 when the server there answers GET /health
                                               with 200, else 1 (a container's health check)
  grasp-server version                         print the version (as --version does)

flags (each also read from the environment variable shown):
)";
  for (const FlagSpec& spec : kFlags) {
    if (spec.scope != Scope::kOneShot) append_flag_help(out, spec);
  }
  out += "  -h, --help, --version\n";
  return out;
}

std::string flags_markdown() {
  std::string out = "| flag | variable | default | meaning |\n|---|---|---|---|\n";
  for (const FlagSpec& spec : kFlags) {
    if (spec.scope == Scope::kOneShot) continue;
    std::string flag = "`--" + std::string(spec.name);
    if (!spec.metavar.empty()) flag += " " + std::string(spec.metavar);
    flag += "`";
    const std::string variable =
        spec.scope == Scope::kServe ? "`" + env_name(spec.name) + "`" : std::string();
    const std::string fallback =
        spec.default_value.empty()
            ? std::string(spec.default_note.empty() ? "none" : spec.default_note)
            : "`" + std::string(spec.default_value) + "`";
    out += "| " + flag + " |" + (variable.empty() ? "" : " " + variable) + " | " + fallback +
           " | " + std::string(spec.meaning) + bounds(spec) + " |\n";
  }
  return out;
}

}  // namespace grasp
