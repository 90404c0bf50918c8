#include "config.h"

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <cstdlib>
#include <thread>

#include "error.h"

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
  char* end = nullptr;
  const double value = std::strtod(text.c_str(), &end);
  if (text.empty() || end != text.c_str() + text.size() || !(value >= 0.0 && value <= 1.0)) {
    bad(flag + " must be a number from 0 to 1, not '" + text + "'");
  }
  return value;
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

// Sets one option by its flag name (without dashes); false when the name is unknown.
bool set_option(Config& c, const std::string& name, const std::string& value) {
  const std::string flag = "--" + name;
  if (name == "host") {
    c.host = value;
  } else if (name == "port") {
    c.port = static_cast<int>(to_count(flag, value, 0, 65535));
  } else if (name == "db") {
    c.db = value;
  } else if (name == "models") {
    c.models = value;
  } else if (name == "threads") {
    c.threads = to_count(flag, value, 1, 256);
  } else if (name == "queue") {
    c.queue = to_count(flag, value, 0, 4096);
  } else if (name == "log-format") {
    if (value != "text" && value != "json")
      bad(flag + " must be text or json, not '" + value + "'");
    c.log_format = value;
  } else if (name == "opencv-threads") {
    c.opencv_threads = to_count(flag, value, 0, 256);
  } else if (name == "max-body-mb") {
    c.max_body_mb = to_count(flag, value, 1, 4096);
  } else if (name == "max-image-pixels") {
    c.max_image_pixels = to_count(flag, value, 1, 1'000'000'000);
  } else if (name == "static") {
    c.static_dir = value;
  } else if (name == "api-key") {
    c.api_key = value;
  } else if (name == "read-key") {
    c.read_key = value;
  } else if (name == "cors-origin") {
    c.cors_origins.push_back(value);
  } else if (name == "drain-seconds") {
    c.drain_seconds = to_count(flag, value, 0, 3600);
  } else if (name == "max-connections") {
    c.max_connections = to_count(flag, value, 8, 1'000'000);
  } else if (name == "keep-alive-seconds") {
    c.keep_alive_seconds = to_count(flag, value, 1, 3600);
  } else if (name == "request-timeout-seconds") {
    c.request_timeout_seconds = to_count(flag, value, 1, 3600);
  } else if (name == "label-studio-url") {
    c.label_studio_url = value;
  } else if (name == "label-studio-token") {
    c.label_studio_token = value;
  } else if (name == "label-studio-object-field") {
    if (value.empty()) bad(flag + " must name a task data field");
    c.label_studio_object_field = value;
  } else if (name == "label-studio-image-host") {
    std::size_t start = 0;
    for (std::size_t comma = 0; comma != std::string::npos; start = comma + 1) {
      comma = value.find(',', start);
      const std::string entry = value.substr(start, comma - start);
      if (!entry.empty()) c.label_studio_image_hosts.push_back(image_host(flag, entry));
    }
  } else if (name == "label-studio-basic-auth") {
    if (value.find(':') == std::string::npos) bad(flag + " must be user:password");
    c.label_studio_basic_auth = value;
  } else if (name == "wordnet") {
    c.wordnet = value;
  } else if (name == "object") {
    c.object = value;
  } else if (name == "roi") {
    c.roi = value;
  } else if (name == "affordance") {
    c.affordance = value;
  } else if (name == "smoothing") {
    c.smoothing = to_fraction(flag, value);
  } else {
    return false;
  }
  return true;
}

const char* const kEnvironmentFlags[] = {"host",
                                         "port",
                                         "db",
                                         "models",
                                         "threads",
                                         "queue",
                                         "log-format",
                                         "opencv-threads",
                                         "max-body-mb",
                                         "static",
                                         "api-key",
                                         "max-image-pixels",
                                         "wordnet",
                                         "label-studio-url",
                                         "label-studio-token",
                                         "label-studio-object-field",
                                         "label-studio-basic-auth",
                                         "label-studio-image-host",
                                         "read-key",
                                         "cors-origin",
                                         "drain-seconds",
                                         "max-connections",
                                         "keep-alive-seconds",
                                         "request-timeout-seconds"};

std::string env_name(const std::string& flag) {
  std::string name = "GRASP_";
  for (char ch : flag) name.push_back(ch == '-' ? '_' : static_cast<char>(std::toupper(ch)));
  return name;
}

}  // namespace

Config parse_config(const std::vector<std::string>& args,
                    const std::function<const char*(const char*)>& getenv) {
  Config c;
  for (const char* flag : kEnvironmentFlags) {
    if (const char* value = getenv(env_name(flag).c_str())) {
      try {
        set_option(c, flag, value);
      } catch (const Error& e) {
        bad(env_name(flag) + ": " + e.what());
      }
    }
  }
  std::size_t i = 0;
  if (!args.empty() && args[0].rfind("-", 0) != 0) c.command = args[i++];
  for (; i < args.size(); ++i) {
    const std::string& arg = args[i];
    if (arg == "-h" || arg == "--help") {
      c.command = "help";
    } else if (arg == "--version") {
      c.command = "version";
    } else if (arg == "--replace") {
      c.replace = true;
    } else if (arg == "--keep-images") {
      c.keep_images = true;
    } else if (arg == "--json") {
      c.json = true;
    } else if (arg.rfind("--", 0) == 0) {
      std::string name = arg.substr(2);
      std::string value;
      const auto eq = name.find('=');
      if (eq != std::string::npos) {
        value = name.substr(eq + 1);
        name.erase(eq);
      } else {
        if (i + 1 >= args.size()) bad(arg + " needs a value");
        value = args[++i];
      }
      if (!set_option(c, name, value)) bad("unknown flag " + arg + " (see --help)");
    } else {
      c.files.push_back(arg);
    }
  }
  const std::string& cmd = c.command;
  if (cmd != "serve" && cmd != "recognize" && cmd != "evaluate" && cmd != "import-csv" &&
      cmd != "export-csv" && cmd != "health" && cmd != "help" && cmd != "version") {
    bad("unknown command '" + cmd + "' (see --help)");
  }
  if (cmd == "recognize" && c.files.size() != 1) bad("recognize takes one IMAGE file");
  if (cmd == "evaluate" && c.files.size() != 1) bad("evaluate takes one labelled folder DIR");
  if (cmd == "import-csv" && c.files.size() != 1) bad("import-csv takes one CSV file");
  if (cmd == "export-csv" && c.files.size() > 1) bad("export-csv takes at most one output file");
  if (!c.read_key.empty() && c.api_key.empty()) {
    bad("--read-key needs --api-key too: with reads closed, writes must not stay open");
  }
  if ((cmd == "serve" || cmd == "health") && !c.files.empty())
    bad("unexpected argument '" + c.files[0] + "'");
  const std::size_t cores = std::max(1u, std::thread::hardware_concurrency());
  if (c.threads == 0) c.threads = cores;
  // A server's workers share the cores: each forward on cores / workers threads, so that a busy
  // server never runs more threads than cores. A one-off command's single image gets them all.
  if (c.opencv_threads == 0 && cmd == "serve")
    c.opencv_threads = std::max<std::size_t>(1, cores / c.threads);
  return c;
}

std::string usage() {
  return R"(grasp-server: grasp-type recognition leveraging object affordance

usage:
  grasp-server [serve] [flags]                 run the HTTP server
  grasp-server recognize IMAGE [--object NAME] [--roi x,y,w,h] [--affordance varied|uniform]
                         [--smoothing A]       print the recognition JSON for one image
  grasp-server evaluate DIR [--json]           the paper's Table I on a labelled folder:
                                               DIR/labels.csv (image,object,grasp), or
                                               DIR/<grasp>/<image> with DIR/objects.csv
  grasp-server import-csv FILE [--replace]     import affordances (reference CSV layout)
  grasp-server export-csv [FILE] [--affordance varied|uniform]
                                               write affordances as CSV (stdout without FILE)
  grasp-server health [--host ADDR] [--port N] exit 0 when the server there answers GET /health
                                               with 200, else 1 (a container's health check)

flags (each also read from the environment variable shown):
  --host ADDR             GRASP_HOST              listen address        [127.0.0.1]
  --port N                GRASP_PORT              listen port, 0 = any  [8080]
  --db PATH               GRASP_DB                SQLite affordance database, created and
                                                  seeded when new       [data/affordances.db]
  --models DIR            GRASP_MODELS            model directory with model.json
                                                  [build/models/default]
  --threads N             GRASP_THREADS           inference workers, each with its own copy of
                                                  the networks [the number of cores]
  --queue N               GRASP_QUEUE             images that may wait for a worker; past that,
                                                  503 with Retry-After [32]
  --log-format F          GRASP_LOG_FORMAT        text, or json (one object per line) [text]
  --opencv-threads N      GRASP_OPENCV_THREADS    OpenCV's threads inside each forward pass;
                                                  0 = cores / --threads when serving, else
                                                  one per core [0]
  --max-body-mb N         GRASP_MAX_BODY_MB       largest request body in MiB [32]
  --max-image-pixels N    GRASP_MAX_IMAGE_PIXELS  largest image, width x height [40000000]
  --static DIR            GRASP_STATIC            web page folder served at / [static]
  --api-key KEY           GRASP_API_KEY           admin key: require "Authorization: Bearer KEY"
                                                  on writes
  --read-key KEY          GRASP_READ_KEY          require this key (or the admin key) on reads;
                                                  /health stays open; needs --api-key
  --cors-origin ORIGIN    GRASP_CORS_ORIGIN       allow this browser origin (repeatable, or a
                                                  comma list; "*" for any); CORS is off without
  --drain-seconds N       GRASP_DRAIN_SECONDS     on SIGTERM, how long in-flight requests may
                                                  finish while new ones get 503 [10]
  --max-connections N     GRASP_MAX_CONNECTIONS   connections open at once; past it the longest
                                                  idle one is closed, or the new one gets 503
                                                  [1024]
  --keep-alive-seconds N  GRASP_KEEP_ALIVE_SECONDS  how long an idle connection stays open [15]
  --request-timeout-seconds N
                          GRASP_REQUEST_TIMEOUT_SECONDS  a request's headers must arrive within
                                                  it, its body within it plus 1 s per 16 KiB
                                                  (else 408) [10]
  --wordnet DIR           GRASP_WORDNET           WordNet 3.0 database for unknown object names
                                                  [/usr/share/wordnet]
  --label-studio-url URL   GRASP_LABEL_STUDIO_URL   Label Studio, for relative task image URLs
  --label-studio-token T   GRASP_LABEL_STUDIO_TOKEN sent to it as "Authorization: Token T"; a
                                                  personal access token (a JWT) is exchanged at
                                                  its /api/token/refresh/ and sent as "Bearer"
  --label-studio-image-host HOST[:PORT]
                           GRASP_LABEL_STUDIO_IMAGE_HOST  another host task images may come from
                                                  (repeatable, or a comma list); no other is
                                                  fetched
  --label-studio-object-field F
                           GRASP_LABEL_STUDIO_OBJECT_FIELD  task data field with the object [object]
  --label-studio-basic-auth USER:PASS
                           GRASP_LABEL_STUDIO_BASIC_AUTH    HTTP Basic required on /ls routes
  --keep-images                                   store annotated images, not only their hashes
  -h, --help, --version
)";
}

}  // namespace grasp
