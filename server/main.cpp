// The composition root: parses the command line and runs the Application (application.h) the
// command asks for.
#include <malloc.h>
#include <signal.h>
#include <sys/resource.h>
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <iostream>
#include <sstream>
#include <thread>

#include "application.h"
#include "config.h"
#include "error.h"
#include "evaluation.h"
#include "health_probe.h"
#include "json_codec.h"
#include "labelled_folder.h"
#include "log.h"
#include "model_loader.h"
#include "postgres.h"
#include "video_codec.h"
#include "video_frames.h"
#include "warm_up_image.h"

namespace grasp {
namespace {

// CMake's project version, as /openapi.json and GET /v2 report it.
constexpr const char* kVersion = GRASP_SERVER_VERSION;

std::string read_file(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw Error(ErrorCode::kInvalidInput, "cannot read " + path);
  std::ostringstream out;
  out << in.rdbuf();
  return out.str();
}

// Whether `path` starts like a video container the video endpoint reads.
bool looks_like_video(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw Error(ErrorCode::kInvalidInput, "cannot read " + path);
  char head[16] = {};
  in.read(head, sizeof head);
  return video_container(std::string_view(head, static_cast<std::size_t>(in.gcount()))).has_value();
}

// One recognition per worker before the server says it is ready, so that the first clients wait
// neither for code to page in nor for buffers to be allocated (nor does RSS grow under them).
// Never fatal: clients already queued may leave it no room, and a model that cannot answer a
// made-up frame will say so to the first real one.
void warm_up(const RecognitionService& recognition, std::size_t workers) {
  try {
    const std::string image = warm_up_jpeg();
    std::vector<RecognitionRequest> requests(workers);
    for (auto& request : requests) request.image = image;
    recognition.recognize_all(requests);
  } catch (const std::exception& e) {
    log_event(LogLevel::kWarning, std::string("skipped the start-up warm-up: ") + e.what());
  }
}

// glibc gives each thread that allocates an arena of its own, up to eight per core, and keeps
// what each arena once held. The HTTP pool has dozens of threads and a connection may land on any
// of them, so RSS crept up for as long as new threads took their first image. One arena per core
// bounds that; MALLOC_ARENA_MAX, when set, is left to rule.
void bound_malloc_arenas() {
  if (std::getenv("MALLOC_ARENA_MAX") != nullptr) return;
  mallopt(M_ARENA_MAX, static_cast<int>(std::max(2u, std::thread::hardware_concurrency())));
}

// Each connection is a descriptor: lift the soft limit (often 1024) toward the hard one, so that
// --max-connections is reachable. Past the hard limit the loop pauses accepting instead.
void raise_open_file_limit(std::size_t connections) {
  rlimit limit{};
  if (getrlimit(RLIMIT_NOFILE, &limit) != 0) return;
  const rlim_t want = static_cast<rlim_t>(connections + 256);
  if (limit.rlim_cur >= want) return;
  limit.rlim_cur = limit.rlim_max == RLIM_INFINITY ? want : std::min(want, limit.rlim_max);
  setrlimit(RLIMIT_NOFILE, &limit);
  if (limit.rlim_cur < want) {
    log_event(LogLevel::kWarning, "the open-file limit is below --max-connections",
              {{"limit", std::to_string(limit.rlim_cur), true},
               {"max_connections", std::to_string(connections), true}});
  }
}

int serve(const Config& config) {
  bound_malloc_arenas();
  // Block the stop signals in every thread; one thread waits for them below.
  sigset_t signals;
  sigemptyset(&signals);
  sigaddset(&signals, SIGINT);
  sigaddset(&signals, SIGTERM);
  pthread_sigmask(SIG_BLOCK, &signals, nullptr);

  Application app(config);
  raise_open_file_limit(config.max_connections);
  app.start_workers();
  api::HttpServer& server = app.http();
  const int port = server.bind(config.host, config.port);
  log_event(LogLevel::kInfo, "listening on http://" + config.host + ":" + std::to_string(port),
            {{"db", postgres::redact_url(config.db)},
             {"threads", std::to_string(config.threads), true},
             {"queue", std::to_string(config.queue), true},
             {"opencv_threads", std::to_string(config.opencv_threads), true}});
  for (const std::string& missing : app.missing_parts()) log_event(LogLevel::kWarning, missing);
  std::atomic<bool> listen_returned{false};
  std::thread listener([&server, &listen_returned] {
    server.listen();
    listen_returned = true;
  });
  // httplib's stop() does nothing until listen() runs, so a failed model load (or a signal, which
  // stays pending until the sigwait below) could otherwise leave the server up for good.
  while (!server.is_running() && !listen_returned) {
    std::this_thread::sleep_for(std::chrono::milliseconds(1));
  }
  std::atomic<bool> stopped_by_itself{false};
  std::thread stopper([&server, &app, signals, &config, &stopped_by_itself] {
    int received = 0;
    sigwait(&signals, &received);
    if (stopped_by_itself) return;  // woken below, not signalled: nothing to drain or say
    log_event(LogLevel::kInfo,
              std::string("received ") + (received == SIGINT ? "SIGINT" : "SIGTERM") +
                  ", draining for up to " + std::to_string(config.drain_seconds) + " s");
    // A training job is no request in flight: it stops at its next step and swaps nothing in.
    app.training().stop();
    server.drain(std::chrono::seconds(config.drain_seconds));
  });

  int status = 0;
  try {
    server.set_readiness(api::Readiness::kLoading, "loading the model in " + config.models);
    const auto load_start = std::chrono::steady_clock::now();
    app.load_model();
    app.follow_store();
    server.set_model_load_seconds(
        std::chrono::duration<double>(std::chrono::steady_clock::now() - load_start).count());
    warm_up(app.recognition(), config.threads);
    server.set_readiness(api::Readiness::kReady, "");
    const auto model = app.serving().require();
    log_event(LogLevel::kInfo, "serving model '" + model->info().name + "'",
              {{"kind", model->info().kind},
               {"models", config.models},
               {"fingerprint", model->fingerprint}});
  } catch (const Error& e) {
    log_event(LogLevel::kError, std::string("cannot load the model: ") + e.what());
    server.set_readiness(api::Readiness::kFailed, e.what());
    server.stop();
    status = 1;
  }
  listener.join();
  // The server stopped by itself (a failed load): wake the signal thread so it can end.
  stopped_by_itself = true;
  pthread_kill(stopper.native_handle(), SIGTERM);
  stopper.join();
  app.training().wait();
  log_event(LogLevel::kInfo, "stopped");
  return status;
}

// recognize VIDEO: the segments, one a line (with --json, the endpoint's whole answer).
int recognize_video_once(const Config& config, Application& app) {
  VideoRecognitionRequest request;
  request.video.path = config.files[0];
  request.video.sample_fps = config.fps.value_or(0.0);
  if (config.roi) request.video.roi = parse_roi(*config.roi);
  request.object = config.object;
  request.affordance_kind = config.affordance;
  request.smoothing = config.smoothing;
  const VideoInfo info = app.video().check(request);
  api::Json frames = api::Json::array();
  const VideoRecognition result = app.video().recognize(request, [&](const FrameRecognition& f) {
    if (config.json) frames.push_back(api::encode_video_frame(f));
  });
  if (config.json) {
    std::cout << api::encode_video(result.model->info(), info, std::move(frames), result).dump(2)
              << "\n";
    return 0;
  }
  const std::vector<std::string>& labels = result.model->info().labels;
  for (const GraspSegment& s : result.segments) {
    char line[256];
    std::snprintf(line, sizeof line, "%8.3f %8.3f  frames %5zu-%-5zu  %-24s p=%.3f  %s", s.start,
                  s.end, result.frame_indices[s.first], result.frame_indices[s.last],
                  labels[s.grasp].c_str(), s.mean_probability, s.object.c_str());
    std::cout << line << "\n";
  }
  std::cout << result.segments.size() << " segments over " << result.frames << " frames ("
            << info.seconds << " s at " << info.fps << " fps); network runs:";
  for (const auto& [network, runs] : result.network_runs)
    std::cout << " " << network << " " << runs;
  std::cout << "\n";
  return 0;
}

int recognize_once(const Config& config) {
  Application app(config);
  app.load_model();
  if (looks_like_video(config.files[0])) return recognize_video_once(config, app);
  if (config.fps) {
    throw Error(ErrorCode::kInvalidInput,
                "--fps is for a video; " + config.files[0] + " is no video this server reads");
  }
  RecognitionRequest request;
  const std::string image = read_file(config.files[0]);
  request.image = image;
  request.object = config.object;
  if (config.roi) request.roi = parse_roi(*config.roi);
  request.affordance_kind = config.affordance;
  request.smoothing = config.smoothing;
  std::cout << api::encode_recognition(app.recognition().recognize(request)).dump(2) << "\n";
  return 0;
}

// A progress bar on stderr, redrawn in place on a terminal and every tenth otherwise.
void show_progress(std::size_t done, std::size_t total) {
  const bool terminal = isatty(STDERR_FILENO);
  if (!terminal && done != total && done % std::max<std::size_t>(1, total / 10) != 0) return;
  const std::size_t width = 30, filled = width * done / total;
  std::fprintf(stderr, "%s[%s%s] %zu/%zu%s", terminal ? "\r" : "", std::string(filled, '#').c_str(),
               std::string(width - filled, ' ').c_str(), done, total,
               terminal && done != total ? "" : "\n");
}

int evaluate(const Config& config) {
  Application app(config);
  app.load_model();
  const std::vector<LabelledImage> images = read_labelled_folder(config.files[0]);
  std::vector<EvaluationSample> samples;
  for (std::size_t i = 0; i < images.size(); ++i) {
    const std::string bytes = read_file(images[i].path);
    RecognitionRequest request;
    request.image = bytes;
    request.object = images[i].object;
    request.affordance_kind = config.affordance;
    try {
      samples.push_back(to_sample(app.recognition().recognize(request), images[i].grasp));
    } catch (const Error& e) {
      throw Error(e.code(), images[i].path + ": " + e.what());
    }
    show_progress(i + 1, images.size());
  }
  const EvaluationReport report =
      evaluate_predictions(samples, app.serving().require()->info().labels);
  if (config.json) {
    std::cout << api::encode_evaluation(report).dump(2) << "\n";
  } else {
    std::cout << format_report(report) << "\n" << format_confusion(report);
  }
  return 0;
}

int import_csv(const Config& config) {
  Application app(config);
  const ImportSummary summary =
      app.affordances().import_csv(read_file(config.files[0]), config.replace);
  std::cout << "imported " << summary.objects << " objects";
  if (summary.tasks > 0) std::cout << " and " << summary.tasks << " tasks";
  std::cout << " over " << summary.grasp_types << " grasp types into "
            << postgres::redact_url(config.db) << " (revision " << summary.revision << ")\n";
  return 0;
}

int export_csv(const Config& config) {
  Application app(config);
  const std::string csv = app.affordances().export_csv(config.affordance, config.task_layout);
  if (config.files.empty()) {
    std::cout << csv;
    return 0;
  }
  std::ofstream out(config.files[0], std::ios::binary);
  out << csv;
  if (!out.flush()) throw Error(ErrorCode::kInternal, "cannot write " + config.files[0]);
  return 0;
}

int run(const std::vector<std::string>& args) {
  const Config config = parse_config(args, [](const char* name) { return std::getenv(name); });
  set_log_format(config.log_format);
  set_inference_threads(config.opencv_threads);
  switch (config.command) {
    case Command::kHelp:
      std::cout << usage();
      return 0;
    case Command::kVersion:
      std::cout << "grasp-server " << kVersion << "\n";
      return 0;
    case Command::kHealth:
      return probe_health(config.host, config.port, std::cout);
    case Command::kRecognize:
      return recognize_once(config);
    case Command::kEvaluate:
      return evaluate(config);
    case Command::kImportCsv:
      return import_csv(config);
    case Command::kExportCsv:
      return export_csv(config);
    case Command::kServe:
      break;
  }
  return serve(config);
}

}  // namespace
}  // namespace grasp

int main(int argc, char** argv) {
  try {
    return grasp::run(std::vector<std::string>(argv + 1, argv + argc));
  } catch (const grasp::Error& e) {
    std::fprintf(stderr, "grasp-server: %s\n", e.what());
    return e.code() == grasp::ErrorCode::kInvalidInput ? 2 : 1;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "grasp-server: %s\n", e.what());
    return 1;
  }
}
