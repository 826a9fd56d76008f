// Endpoint rules of the server: which addresses only this machine reaches, and what a viewer is
// told to connect to.
#include <stdexcept>
#include <string>

#include "tilecast/transport/server.hpp"

namespace tilecast::transport {

namespace {

struct TcpEndpoint {
  std::string host, port;
};

// "tcp://HOST:PORT" split; HOST may be "[v6]". Throws std::invalid_argument for other shapes.
TcpEndpoint splitTcp(const std::string& endpoint) {
  const std::string scheme = "tcp://";
  if (endpoint.compare(0, scheme.size(), scheme) != 0)
    throw std::invalid_argument("endpoint '" + endpoint + "': expected tcp://HOST:PORT");
  const std::size_t colon = endpoint.rfind(':');
  if (colon == std::string::npos || colon < scheme.size() || colon + 1 == endpoint.size())
    throw std::invalid_argument("endpoint '" + endpoint + "': expected tcp://HOST:PORT");
  return {endpoint.substr(scheme.size(), colon - scheme.size()), endpoint.substr(colon + 1)};
}

bool isWildcard(const std::string& host) { return host == "*" || host == "0.0.0.0" || host == "[::]" || host == "::"; }

}  // namespace

bool isLoopbackEndpoint(const std::string& endpoint) {
  if (endpoint.rfind("ipc://", 0) == 0 || endpoint.rfind("inproc://", 0) == 0) return true;
  TcpEndpoint e;
  try {
    e = splitTcp(endpoint);
  } catch (const std::invalid_argument&) {
    return false;
  }
  // ZeroMQ's "tcp://eth0:P" binds an interface by name; only "lo" is loopback.
  return e.host.rfind("127.", 0) == 0 || e.host == "localhost" || e.host == "[::1]" || e.host == "::1" ||
         e.host == "lo";
}

std::string advertisedEndpoint(const std::string& bound, const std::string& host) {
  if (bound.rfind("tcp://", 0) != 0) return bound;  // ipc, inproc: the same name everywhere
  const TcpEndpoint e = splitTcp(bound);
  if (!host.empty()) return "tcp://" + host + ":" + e.port;
  if (isWildcard(e.host))
    throw std::invalid_argument("the tile endpoint " + bound +
                                " listens on every interface, an address no viewer can connect to: give the host "
                                "viewers reach this machine by (tilecast serve --advertise HOST)");
  return bound;
}

}  // namespace tilecast::transport
