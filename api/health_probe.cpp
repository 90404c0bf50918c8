#include "health_probe.h"

#include <httplib.h>

namespace grasp {
namespace {

std::string loopback_for(const std::string& host) {
  if (host.empty() || host == "0.0.0.0") return "127.0.0.1";
  if (host == "::" || host == "[::]") return "::1";
  return host;
}

}  // namespace

int probe_health(const std::string& host, int port, std::ostream& out) {
  const std::string target = loopback_for(host);
  httplib::Client client(target, port);
  client.set_connection_timeout(2);
  client.set_read_timeout(3);
  client.set_write_timeout(2);
  const std::string where = "http://" + target + ":" + std::to_string(port) + "/health";
  const httplib::Result result = client.Get("/health");
  if (!result) {
    out << where << ": no answer (" << httplib::to_string(result.error()) << ")\n";
    return 1;
  }
  out << where << ": " << result->status << " " << result->body;
  if (result->body.empty() || result->body.back() != '\n') out << "\n";
  return result->status == 200 ? 0 : 1;
}

}  // namespace grasp
