// The process's ZAP handler (ZeroMQ RFC 27): it decides, for every CURVE connection to a server
// socket, whether the client's public key is allowed. Without a handler a CURVE server admits any
// key, so one runs whenever a secured server exists. Servers register a domain of their own
// (ZMQ_ZAP_DOMAIN on their sockets) with its allowed keys.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

namespace tilecast::transport {

class ZapHandler {
 public:
  // Starts the handler on first use: when this returns it is bound, so a socket that binds after
  // is never admitted unchecked. Lives until the process's ZeroMQ context goes.
  static ZapHandler& instance();

  // Replaces the keys (Z85) a domain admits. Thread-safe.
  void allow(const std::string& domain, const std::vector<std::string>& publicKeys);
  // Forgets a domain: its connections are refused from now on.
  void forget(const std::string& domain);
  // Connections refused so far for a domain.
  std::uint64_t refused(const std::string& domain) const;
  // A domain name not used before in this process.
  static std::string newDomain();

  ZapHandler(const ZapHandler&) = delete;
  ZapHandler& operator=(const ZapHandler&) = delete;
  ~ZapHandler();

 private:
  ZapHandler();
  struct Impl;
  Impl* m_impl;
};

}  // namespace tilecast::transport
