// A small HTTP load generator for the benchmarks: N clients, each on its own keep-alive
// connection, send the same kind of request (cycling through the given bodies, so repeated images
// can differ in bytes) to a server on 127.0.0.1, for a bounded number of requests and seconds.
// Prints one JSON line: throughput, latency percentiles, errors, and the client's own CPU time per
// request; --samples keeps every latency, for pooling runs. --self-test loads an in-process canned
// responder instead: the most the generator can measure on this machine.
//
//   http_load --url 'http://127.0.0.1:PORT/v1/recognize?object=apple' --body a.jpg --body b.jpg
//       --content-type image/jpeg --connections 8 --seconds 10 --requests 100000 --warmup 16

#include <sys/resource.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <iterator>
#include <limits>
#include <memory>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <vector>

#include "canned_server.h"
#include "load_driver.h"

namespace grasp::bench {
namespace {

struct Options {
  std::string label;
  int port = 0;
  std::string target;  // path and query
  std::string method;
  std::vector<std::string> bodies;
  std::string content_type;
  std::vector<std::string> headers;
  int connections = 1;
  long requests = 0;     // measured requests at most; 0 when only seconds bound the run
  double seconds = 0.0;  // measured seconds at most; 0 when only requests bound it
  long warmup = 0;
  long timeout_ms = 30000;
  std::string samples;     // a file for every 2xx latency, in ms, one a line
  bool self_test = false;  // load an in-process canned responder instead of --url
};

[[noreturn]] void usage(const std::string& problem) {
  std::fprintf(stderr,
               "http_load: %s\nusage: http_load (--url http://127.0.0.1:PORT/PATH | --self-test)\n"
               "  [--method M]"
               " [--body FILE]... [--data TEXT]... [--content-type T] [--header 'K: V']...\n"
               "  --connections N (--requests N | --seconds S | both) [--warmup N]\n"
               "  [--timeout-ms MS] [--label TEXT] [--samples FILE]\n",
               problem.c_str());
  std::exit(2);
}

std::string read_file(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) usage("cannot read " + path);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

// Only http://127.0.0.1[:port][/path]: the benchmark must never load another machine.
void parse_url(const std::string& url, Options& o) {
  const std::string scheme = "http://127.0.0.1";
  if (url.rfind(scheme, 0) != 0) usage("refusing " + url + ": only http://127.0.0.1 is loaded");
  std::string rest = url.substr(scheme.size());
  o.port = 80;
  if (!rest.empty() && rest[0] == ':') {
    char* end = nullptr;
    const long port = std::strtol(rest.c_str() + 1, &end, 10);
    if (end == rest.c_str() + 1 || port < 1 || port > 65535) usage("bad port in " + url);
    o.port = static_cast<int>(port);
    rest = end;
  }
  if (!rest.empty() && rest[0] != '/') usage("refusing " + url + ": only http://127.0.0.1");
  o.target = rest.empty() ? "/" : rest;
}

double to_number(const std::string& flag, const std::string& text, double lo, double hi) {
  char* end = nullptr;
  const double value = std::strtod(text.c_str(), &end);
  if (text.empty() || *end != '\0' || !(value >= lo && value <= hi)) {
    usage(flag + " must be a number from " + std::to_string(lo) + " to " + std::to_string(hi));
  }
  return value;
}

Options parse(int argc, char** argv) {
  Options o;
  bool have_url = false;
  for (int i = 1; i < argc; ++i) {
    const std::string flag = argv[i];
    if (flag == "--self-test") {
      o.self_test = true;
      continue;
    }
    if (i + 1 >= argc) usage(flag + " needs a value");
    const std::string value = argv[++i];
    if (flag == "--url") {
      parse_url(value, o);
      have_url = true;
    } else if (flag == "--method") {
      o.method = value;
    } else if (flag == "--body") {
      o.bodies.push_back(read_file(value));
    } else if (flag == "--data") {
      o.bodies.push_back(value);
    } else if (flag == "--content-type") {
      o.content_type = value;
    } else if (flag == "--header") {
      o.headers.push_back(value);
    } else if (flag == "--connections") {
      o.connections = static_cast<int>(to_number(flag, value, 1, 256));
    } else if (flag == "--requests") {
      o.requests = static_cast<long>(to_number(flag, value, 1, 1e8));
    } else if (flag == "--seconds") {
      o.seconds = to_number(flag, value, 0.1, 3600);
    } else if (flag == "--warmup") {
      o.warmup = static_cast<long>(to_number(flag, value, 0, 1e6));
    } else if (flag == "--timeout-ms") {
      o.timeout_ms = static_cast<long>(to_number(flag, value, 1, 600000));
    } else if (flag == "--label") {
      o.label = value;
    } else if (flag == "--samples") {
      o.samples = value;
    } else {
      usage("unknown flag " + flag);
    }
  }
  if (have_url == o.self_test) usage("give one of --url and --self-test");
  if (o.requests == 0 && o.seconds == 0.0) usage("bound the run: --requests, --seconds or both");
  if (o.method.empty()) o.method = o.bodies.empty() ? "GET" : "POST";
  if (!o.bodies.empty() && o.content_type.empty()) usage("a body needs --content-type");
  return o;
}

// The complete bytes of each request, built once so that sending one costs a single send().
std::vector<std::string> build_requests(const Options& o) {
  std::vector<std::string> out;
  const std::vector<std::string> bodies =
      o.bodies.empty() ? std::vector<std::string>{""} : o.bodies;
  for (const std::string& body : bodies) {
    std::string r = o.method + " " + o.target +
                    " HTTP/1.1\r\nHost: 127.0.0.1:" + std::to_string(o.port) +
                    "\r\nUser-Agent: grasp-http-load\r\n";
    for (const std::string& h : o.headers) r += h + "\r\n";
    if (!o.bodies.empty() || o.method == "POST" || o.method == "PUT") {
      if (!o.content_type.empty()) r += "Content-Type: " + o.content_type + "\r\n";
      r += "Content-Length: " + std::to_string(body.size()) + "\r\n";
    }
    r += "\r\n" + body;
    out.push_back(std::move(r));
  }
  return out;
}

double cpu_seconds() {
  rusage usage{};
  getrusage(RUSAGE_SELF, &usage);
  const auto seconds = [](const timeval& t) { return t.tv_sec + t.tv_usec / 1e6; };
  return seconds(usage.ru_utime) + seconds(usage.ru_stime);
}

// Nearest-rank percentile of sorted values.
double percentile(const std::vector<double>& sorted, double p) {
  if (sorted.empty()) return 0.0;
  const auto rank = static_cast<std::size_t>(std::ceil(p / 100.0 * sorted.size()));
  return sorted[std::min(sorted.size(), std::max<std::size_t>(rank, 1)) - 1];
}

// The label as a JSON string; bytes that are not UTF-8 become U+FFFD.
std::string json_string(const std::string& s) {
  return nlohmann::json(s).dump(-1, ' ', false, nlohmann::json::error_handler_t::replace);
}

}  // namespace
}  // namespace grasp::bench

int main(int argc, char** argv) {
  using namespace grasp::bench;
  Options o = parse(argc, argv);
  std::unique_ptr<CannedServer> canned;
  if (o.self_test) {
    canned = std::make_unique<CannedServer>();
    o.port = canned->port();
    o.target = "/";
    if (!o.bodies.empty() || o.method != "GET") usage("--self-test sends bodiless GETs");
  }
  const std::vector<std::string> requests = build_requests(o);
  LoadDriver driver(o.port, o.connections, std::chrono::milliseconds(o.timeout_ms));
  const auto forever = Clock::time_point::max();
  if (o.warmup > 0) driver.run(requests, o.warmup, forever);
  const long warm_connects = driver.connects();

  const long budget = o.requests > 0 ? o.requests : std::numeric_limits<long>::max();
  const auto deadline = o.seconds > 0.0
                            ? Clock::now() + std::chrono::duration_cast<Clock::duration>(
                                                 std::chrono::duration<double>(o.seconds))
                            : forever;
  const double cpu_before = cpu_seconds();
  LoadResult r = driver.run(requests, budget, deadline);
  const double cpu = cpu_seconds() - cpu_before;

  std::sort(r.latencies_ms.begin(), r.latencies_ms.end());
  if (!o.samples.empty()) {
    std::ofstream out(o.samples);
    for (double ms : r.latencies_ms) out << ms << '\n';
    if (!out) usage("cannot write " + o.samples);
  }
  long total = 0;
  for (const auto& [status, n] : r.statuses) total += n;
  const long ok = static_cast<long>(r.latencies_ms.size());
  std::ostringstream statuses;
  for (const auto& [status, n] : r.statuses) {
    statuses << (statuses.tellp() > 0 ? ", " : "") << '"' << status << "\": " << n;
  }
  std::printf(
      "{\"label\": %s, \"connections\": %d, \"warmup\": %ld, \"requests\": %ld, \"ok\": %ld, "
      "\"errors\": %ld, \"seconds\": %.3f, \"rps\": %.2f, \"p50_ms\": %.3f, \"p90_ms\": %.3f, "
      "\"p99_ms\": %.3f, \"max_ms\": %.3f, \"connects\": %ld, "
      "\"client_cpu_us_per_request\": %.2f, \"statuses\": {%s}}\n",
      json_string(o.label).c_str(), o.connections, o.warmup, total, ok, total - ok, r.seconds,
      r.seconds > 0 ? ok / r.seconds : 0.0, percentile(r.latencies_ms, 50),
      percentile(r.latencies_ms, 90), percentile(r.latencies_ms, 99),
      r.latencies_ms.empty() ? 0.0 : r.latencies_ms.back(), driver.connects() - warm_connects,
      total > 0 ? 1e6 * cpu / total : 0.0, statuses.str().c_str());
  return 0;
}
