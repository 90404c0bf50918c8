#pragma once

#include <ostream>
#include <string>

namespace grasp {

// `grasp-server health`: asks a running server's GET /health, as a container's health check does
// (no curl in the image). A wildcard listen address (0.0.0.0, ::, empty) is asked on loopback.
// Writes one line about the answer to `out`; returns 0 when it was 200, 1 otherwise (no answer
// within the timeouts included).
int probe_health(const std::string& host, int port, std::ostream& out);

}  // namespace grasp
