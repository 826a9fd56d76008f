// The transport's one ZeroMQ context, shared by all its sockets (a context is thread-safe;
// sockets are not, and each belongs to one thread).
#pragma once

#include <zmq.hpp>

namespace tilecast::transport {

inline zmq::context_t& zmqContext() {
  static zmq::context_t context(1);
  return context;
}

}  // namespace tilecast::transport
