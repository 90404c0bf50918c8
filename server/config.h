#pragma once

#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "affordance.h"
#include "log.h"

namespace grasp {

enum class Command {
  kServe,
  kRecognize,
  kEvaluate,
  kImportCsv,
  kExportCsv,
  kHealth,
  kHelp,
  kVersion
};

// Everything the command line and the environment can set. Each flag --x-y has the variable
// GRASP_X_Y; a flag beats its variable, which beats the default.
struct Config {
  Command command = Command::kServe;
  std::string host = "127.0.0.1";
  int port = 8080;
  std::string db = "data/affordances.db";
  std::string models = "build/models/default";
  std::size_t threads = 0;  // inference workers; 0 until parsed, then the number of cores
  std::size_t queue = 32;   // images that may wait for a worker before 503
  LogFormat log_format = LogFormat::kText;
  std::size_t opencv_threads = 0;  // threads inside each forward; 0: cores / threads when serving
  std::size_t max_body_mb = 32;
  std::size_t max_image_pixels = 40'000'000;
  std::size_t max_video_seconds = 120;  // a video's duration, /v1/recognize/video
  std::size_t max_video_frames = 3600;  // frames analysed in one video, after sampling
  std::string static_dir = "static";
  std::string api_key;   // the admin key: every write needs it when set
  std::string read_key;  // when set, reads need it or the api_key (/health stays open)
  std::vector<std::string> cors_origins;  // --cors-origin, repeatable, each maybe a comma list
  std::size_t drain_seconds = 10;         // SIGTERM: how long in-flight requests may take to finish
  std::size_t max_connections = 1024;     // open at once; past it idle ones are closed, or 503
  std::size_t keep_alive_seconds = 15;    // a connection's idle time between requests
  std::size_t request_timeout_seconds = 10;  // for a request's headers (its body: more by size)
  // The Label Studio ML backend under /ls.
  std::string label_studio_url;
  std::string label_studio_token;
  std::string label_studio_object_field = "object";
  std::string label_studio_basic_auth;                // user:pass
  std::vector<std::string> label_studio_image_hosts;  // HOST[:PORT], besides Label Studio's own
  bool keep_images = false;
  std::string wordnet = "/usr/share/wordnet";
  // Arguments of the one-shot commands.
  std::vector<std::string> files;  // IMAGE for recognize, FILE for the CSV commands
  std::string object;
  std::optional<std::string> roi;
  AffordanceKind affordance = AffordanceKind::kVaried;
  double smoothing = 0.0;
  // recognize VIDEO: frames analysed per second, 0 for every frame; unset: every frame
  std::optional<double> fps;
  bool replace = false;
  bool task_layout = false;  // export-csv --layout tasks
  bool json = false;         // evaluate: print JSON instead of the table
};

// Parses argv[1..] on top of the environment. invalid_input naming the bad flag or value.
Config parse_config(const std::vector<std::string>& args,
                    const std::function<const char*(const char*)>& getenv);

// --help: the commands, then every serving flag with its variable, meaning and default.
std::string usage();

// README's "Flags" table, from the same table the parser reads (a test holds README to it).
std::string flags_markdown();

}  // namespace grasp
