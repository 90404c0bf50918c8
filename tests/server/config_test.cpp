#include "config.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <fstream>
#include <iterator>
#include <map>
#include <string>
#include <thread>

#include "error.h"

namespace grasp {
namespace {

using Env = std::map<std::string, std::string>;

Config parse(const std::vector<std::string>& args, const Env& env = {}) {
  return parse_config(args, [&env](const char* name) -> const char* {
    auto it = env.find(name);
    return it == env.end() ? nullptr : it->second.c_str();
  });
}

std::string error_of(const std::vector<std::string>& args, const Env& env = {}) {
  try {
    parse(args, env);
  } catch (const Error& e) {
    EXPECT_EQ(e.code(), ErrorCode::kInvalidInput);
    return e.what();
  }
  ADD_FAILURE() << "accepted";
  return "";
}

TEST(ParseConfig, DefaultsServeOnLoopback) {
  const Config c = parse({});
  EXPECT_EQ(c.command, Command::kServe);
  EXPECT_EQ(c.host, "127.0.0.1");
  EXPECT_EQ(c.port, 8080);
  EXPECT_EQ(c.max_body_mb, 32u);
  EXPECT_TRUE(c.api_key.empty());
  const std::size_t cores = std::max(1u, std::thread::hardware_concurrency());
  EXPECT_EQ(c.threads, cores);
  EXPECT_EQ(c.opencv_threads, 1u);  // one worker per core: each forward on its own core
  EXPECT_EQ(c.queue, 32u);
  EXPECT_EQ(c.log_format, LogFormat::kText);
}

TEST(ParseConfig, ReadsTheWorkerQueueAndLogFlags) {
  const Config c = parse({"--queue", "0", "--log-format", "json"}, {{"GRASP_THREADS", "2"}});
  EXPECT_EQ(c.threads, 2u);
  EXPECT_EQ(c.queue, 0u);
  EXPECT_EQ(c.log_format, LogFormat::kJson);
  EXPECT_NE(error_of({"--log-format", "xml"}).find("text or json"), std::string::npos);
  EXPECT_NE(error_of({"--queue", "-1"}).find("--queue"), std::string::npos);
}

TEST(ParseConfig, WorkersShareTheCoresBetweenThemUnlessTold) {
  const std::size_t cores = std::max(1u, std::thread::hardware_concurrency());
  EXPECT_EQ(parse({"--threads", "1"}).opencv_threads, cores);
  EXPECT_EQ(parse({"--threads", std::to_string(4 * cores)}).opencv_threads, 1u);
  EXPECT_EQ(parse({"--threads", "1", "--opencv-threads", "3"}).opencv_threads, 3u);
  EXPECT_EQ(parse({}, {{"GRASP_OPENCV_THREADS", "2"}}).opencv_threads, 2u);
  // A one-off command runs one image: OpenCV keeps its default, one thread per core.
  EXPECT_EQ(parse({"recognize", "x.jpg"}).opencv_threads, 0u);
}

TEST(ParseConfig, ReadsEveryServeFlagInBothSpellings) {
  const Config c = parse({"--host", "0.0.0.0", "--port=9000", "--db", "/tmp/x.db", "--models", "m",
                          "--threads", "3", "--max-body-mb=5", "--static", "web", "--api-key",
                          "s3cret", "--max-image-pixels", "1000", "--opencv-threads", "1"});
  EXPECT_EQ(c.host, "0.0.0.0");
  EXPECT_EQ(c.port, 9000);
  EXPECT_EQ(c.db, "/tmp/x.db");
  EXPECT_EQ(c.models, "m");
  EXPECT_EQ(c.threads, 3u);
  EXPECT_EQ(c.max_body_mb, 5u);
  EXPECT_EQ(c.static_dir, "web");
  EXPECT_EQ(c.api_key, "s3cret");
  EXPECT_EQ(c.max_image_pixels, 1000u);
  EXPECT_EQ(c.opencv_threads, 1u);
}

TEST(ParseConfig, TheEnvironmentSetsDefaultsAndFlagsBeatIt) {
  const Env env = {{"GRASP_PORT", "7000"},
                   {"GRASP_API_KEY", "k"},
                   {"GRASP_MAX_BODY_MB", "2"},
                   {"GRASP_DB", "env.db"}};
  const Config from_env = parse({}, env);
  EXPECT_EQ(from_env.port, 7000);
  EXPECT_EQ(from_env.api_key, "k");
  EXPECT_EQ(from_env.max_body_mb, 2u);
  EXPECT_EQ(from_env.db, "env.db");
  EXPECT_EQ(parse({"--port", "7001"}, env).port, 7001);
}

// A variable's bad value is refused only when no flag replaces it.
TEST(ParseConfig, AFlagReplacesABadVariable) {
  const Env env = {{"GRASP_PORT", "http"}, {"GRASP_LABEL_STUDIO_IMAGE_HOST", "https://x/"}};
  EXPECT_EQ(error_of({"--label-studio-image-host", "cdn.example"}, env),
            "GRASP_PORT: --port must be a whole number from 0 to 65535, not 'http'");
  const Config c = parse({"--port", "9000", "--label-studio-image-host", "cdn.example"}, env);
  EXPECT_EQ(c.port, 9000);
  EXPECT_EQ(c.label_studio_image_hosts, std::vector<std::string>{"cdn.example"});
  EXPECT_EQ(parse({"--help"}, env).command, Command::kHelp);
  EXPECT_EQ(parse({"version"}, env).command, Command::kVersion);
}

// Closed reads need closed writes; the refusal names the variable when the key came from one.
TEST(ParseConfig, AReadKeyNeedsAnAdminKeyNamingWhereItCameFrom) {
  EXPECT_EQ(error_of({"--read-key", "r"}),
            "--read-key needs --api-key too: with reads closed, writes must not stay open");
  EXPECT_EQ(error_of({}, {{"GRASP_READ_KEY", "r"}}),
            "GRASP_READ_KEY (--read-key) needs --api-key too: with reads closed, writes must not "
            "stay open");
  EXPECT_EQ(parse({"--api-key", "a"}, {{"GRASP_READ_KEY", "r"}}).read_key, "r");
  for (const char* command : {"version", "--help", "export-csv"}) {
    SCOPED_TRACE(command);
    EXPECT_NO_THROW(parse({command}, {{"GRASP_READ_KEY", "r"}}));
  }
}

// After "--" every argument is a file, one that begins with a dash too.
TEST(ParseConfig, DoubleDashEndsTheFlags) {
  const Config c = parse({"recognize", "--object", "mug", "--", "--odd.jpg"});
  ASSERT_EQ(c.files, std::vector<std::string>{"--odd.jpg"});
  EXPECT_EQ(c.object, "mug");
  EXPECT_EQ(parse({"import-csv", "--", "-a.csv"}).files, std::vector<std::string>{"-a.csv"});
  EXPECT_EQ(parse({"recognize", "--", "--help"}).command, Command::kRecognize);
  EXPECT_EQ(error_of({"--", "x"}), "unexpected argument 'x'");
}

TEST(ParseConfig, HelpAndVersionTakeNoArguments) {
  EXPECT_EQ(error_of({"help", "junk"}), "help takes no arguments, not 'junk'");
  EXPECT_EQ(error_of({"version", "2"}), "version takes no arguments, not '2'");
  EXPECT_EQ(parse({"help"}).command, Command::kHelp);
  EXPECT_EQ(parse({"recognize", "x.jpg", "--help"}).command, Command::kHelp);
}

TEST(ParseConfig, ReadsTheOneShotCommands) {
  const Config r = parse({"recognize", "photo.jpg", "--object", "mug", "--roi", "1,2,30,40",
                          "--affordance", "uniform", "--smoothing", "0.25"});
  EXPECT_EQ(r.command, Command::kRecognize);
  ASSERT_EQ(r.files.size(), 1u);
  EXPECT_EQ(r.files[0], "photo.jpg");
  EXPECT_EQ(r.object, "mug");
  EXPECT_EQ(r.roi, "1,2,30,40");
  EXPECT_EQ(r.affordance, AffordanceKind::kUniform);
  EXPECT_DOUBLE_EQ(r.smoothing, 0.25);
  const Config i = parse({"import-csv", "a.csv", "--replace"});
  EXPECT_EQ(i.command, Command::kImportCsv);
  EXPECT_TRUE(i.replace);
  EXPECT_TRUE(parse({"export-csv"}).files.empty());
  EXPECT_EQ(parse({"--help"}).command, Command::kHelp);
  EXPECT_EQ(parse({"health", "--port", "9000"}).command, Command::kHealth);
  EXPECT_TRUE(parse({"evaluate", "dir", "--json"}).json);
  EXPECT_TRUE(parse({"export-csv", "--layout", "tasks"}).task_layout);
  EXPECT_FALSE(parse({"export-csv", "--layout=reference"}).task_layout);
  EXPECT_EQ(error_of({"export-csv", "--layout", "wide"}),
            "--layout must be reference or tasks, not 'wide'");
  EXPECT_EQ(error_of({"import-csv", "a.csv", "--layout", "tasks"}),
            "--layout is a flag of export-csv, not of import-csv (see --help)");
}

TEST(ParseConfig, BadValuesNameTheFlag) {
  EXPECT_NE(error_of({"--port", "70000"}).find("--port"), std::string::npos);
  EXPECT_NE(error_of({"--port", "-1"}).find("--port"), std::string::npos);
  EXPECT_NE(error_of({"--threads", "0"}).find("--threads"), std::string::npos);
  EXPECT_NE(error_of({"--opencv-threads", "-2"}).find("--opencv-threads"), std::string::npos);
  EXPECT_NE(error_of({"--max-body-mb", "lots"}).find("--max-body-mb"), std::string::npos);
  EXPECT_NE(error_of({"--smoothing", "2"}).find("--smoothing"), std::string::npos);
  EXPECT_NE(error_of({"--port"}).find("needs a value"), std::string::npos);
  EXPECT_EQ(error_of({"recognize", "x.jpg", "--object", "--roi", "1,2,3,4"}),
            "--object needs a value, not the flag --roi (write --object=VALUE)");
  EXPECT_EQ(parse({"recognize", "x.jpg", "--object=--odd"}).object, "--odd");
  EXPECT_NE(error_of({"--colour", "red"}).find("unknown flag --colour"), std::string::npos);
  EXPECT_NE(error_of({"dance"}).find("unknown command 'dance'"), std::string::npos);
  EXPECT_NE(error_of({"recognize"}).find("one IMAGE"), std::string::npos);
  EXPECT_NE(error_of({"import-csv"}).find("one CSV"), std::string::npos);
  EXPECT_NE(error_of({"serve", "extra"}).find("extra"), std::string::npos);
  EXPECT_NE(error_of({}, {{"GRASP_PORT", "http"}}).find("GRASP_PORT"), std::string::npos);
  EXPECT_NE(error_of({"recognize", "x.jpg", "--affordance", "wide"}).find("varied or uniform"),
            std::string::npos);
  EXPECT_NE(error_of({"--keep-images=yes"}).find("takes no value"), std::string::npos);
  EXPECT_NE(error_of({"health", "extra"}).find("extra"), std::string::npos);
}

// A flag that takes one value, given twice, is refused (which was meant cannot be told); a list's
// flag adds each; a flag beats its variable without counting as twice.
TEST(ParseConfig, AFlagGivenTwiceIsRefusedUnlessItTakesAList) {
  EXPECT_EQ(error_of({"--threads", "2", "--threads=3"}), "--threads is given twice; give it once");
  EXPECT_EQ(error_of({"recognize", "x.jpg", "--object", "mug", "--object", "cup"}),
            "--object is given twice; give it once");
  EXPECT_EQ(error_of({"recognize", "x.jpg", "--json", "--json"}),
            "--json is given twice; give it once");
  const Config lists = parse({"--cors-origin", "https://a.example", "--cors-origin",
                              "https://b.example", "--label-studio-image-host", "a.example",
                              "--label-studio-image-host", "b.example:9000"});
  EXPECT_EQ(lists.cors_origins.size(), 2u);
  EXPECT_EQ(lists.label_studio_image_hosts.size(), 2u);
  EXPECT_EQ(parse({"--port", "9000"}, {{"GRASP_PORT", "8000"}}).port, 9000);
  // A list on the command line replaces its variable's: it narrows, never widens.
  const Config narrowed =
      parse({"--cors-origin", "https://app.example"},
            {{"GRASP_CORS_ORIGIN", "*"}, {"GRASP_LABEL_STUDIO_IMAGE_HOST", "cdn.example"}});
  EXPECT_EQ(narrowed.cors_origins, std::vector<std::string>{"https://app.example"});
  EXPECT_EQ(narrowed.label_studio_image_hosts, std::vector<std::string>{"cdn.example"});
  EXPECT_EQ(
      parse({"--label-studio-image-host", "a.example", "--label-studio-image-host", "b.example"},
            {{"GRASP_LABEL_STUDIO_IMAGE_HOST", "cdn.example"}})
          .label_studio_image_hosts,
      (std::vector<std::string>{"a.example", "b.example"}));
}

// A command's flag given to another command is refused with who reads it, not ignored.
TEST(ParseConfig, AOneShotFlagOfAnotherCommandIsRefused) {
  EXPECT_EQ(error_of({"health", "--replace"}),
            "--replace is a flag of import-csv, not of health (see --help)");
  EXPECT_EQ(error_of({"--object", "mug"}),
            "--object is a flag of recognize, not of serve (see --help)");
  EXPECT_EQ(error_of({"import-csv", "a.csv", "--json"}),
            "--json is a flag of recognize, evaluate, not of import-csv (see --help)");
  EXPECT_NE(error_of({"export-csv", "--fps", "5"}).find("not of export-csv"), std::string::npos);
  EXPECT_EQ(parse({"export-csv", "--affordance", "uniform"}).affordance, AffordanceKind::kUniform);
  EXPECT_EQ(parse({"evaluate", "dir", "--affordance", "uniform"}).affordance,
            AffordanceKind::kUniform);
  EXPECT_TRUE(parse({"recognize", "clip.mp4", "--fps", "5", "--json"}).json);
  // --fps as the API's fps: a number over 0 or "all" (every frame, 0).
  EXPECT_EQ(parse({"recognize", "clip.mp4", "--fps", "2.5"}).fps, 2.5);
  EXPECT_EQ(parse({"recognize", "clip.mp4", "--fps", "all"}).fps, 0.0);
  EXPECT_FALSE(parse({"recognize", "clip.mp4"}).fps);
  EXPECT_NE(error_of({"recognize", "clip.mp4", "--fps", "0"}).find("or \"all\""),
            std::string::npos);
  EXPECT_EQ(parse({"health", "--replace", "--help"}).command, Command::kHelp);
}

// Only the serving flags have variables: a one-shot command's --object is not read from
// GRASP_OBJECT, nor a switch from its would-be variable.
TEST(ParseConfig, OneShotFlagsAndSwitchesHaveNoVariable) {
  const Config c =
      parse({"recognize", "x.jpg"}, {{"GRASP_OBJECT", "mug"}, {"GRASP_KEEP_IMAGES", "1"}});
  EXPECT_TRUE(c.object.empty());
  EXPECT_FALSE(c.keep_images);
}

TEST(Usage, ListsEveryServingFlagWithItsVariableAndDefault) {
  const std::string text = usage();
  for (const char* line : {"--port N", "GRASP_PORT", "[8080]", "GRASP_LABEL_STUDIO_IMAGE_HOST",
                           "--keep-images", "grasp-server health"}) {
    EXPECT_NE(text.find(line), std::string::npos) << line;
  }
  std::size_t start = 0;
  for (std::size_t end = text.find('\n'); end != std::string::npos;
       start = end + 1, end = text.find('\n', start)) {
    EXPECT_LE(end - start, 100u) << text.substr(start, end - start);
  }
}

// README's table is the parser's: a flag added, renamed or re-described in one place only fails
// here, printing the table README should hold.
TEST(Usage, ReadmesFlagTableIsTheParsersTable) {
  std::ifstream in(std::string(GRASP_SOURCE_DIR) + "/README.md");
  ASSERT_TRUE(in) << "cannot read README.md";
  const std::string readme((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  const std::string table = flags_markdown();
  EXPECT_NE(readme.find("## Flags"), std::string::npos);
  EXPECT_NE(readme.find(table), std::string::npos) << "README's Flags table should read:\n"
                                                   << table;
}

}  // namespace
}  // namespace grasp
