#include "zap.hpp"

#include <atomic>
#include <future>
#include <map>
#include <mutex>
#include <set>
#include <thread>

#include <zmq.hpp>
#include <zmq_addon.hpp>

#include "zmq_context.hpp"

namespace tilecast::transport {

struct ZapHandler::Impl {
  mutable std::mutex mutex;
  std::map<std::string, std::set<std::string>> allowed;  // domain -> 32-byte binary keys
  std::map<std::string, std::uint64_t> refusedCount;
  std::atomic<bool> stop{false};
  std::thread thread;

  // The REP socket lives on this thread alone: created, bound, served and closed here.
  void run(std::promise<void>& bound) {
    zmq::socket_t rep(zmqContext(), zmq::socket_type::rep);
    rep.set(zmq::sockopt::linger, 0);
    try {
      rep.bind("inproc://zeromq.zap.01");
    } catch (...) {
      bound.set_exception(std::current_exception());
      return;
    }
    bound.set_value();
    while (!stop.load()) {
      zmq::pollitem_t items[] = {{rep.handle(), 0, ZMQ_POLLIN, 0}};
      try {
        zmq::poll(items, 1, std::chrono::milliseconds(100));
        if (!(items[0].revents & ZMQ_POLLIN)) continue;
        std::vector<zmq::message_t> request;
        if (!zmq::recv_multipart(rep, std::back_inserter(request), zmq::recv_flags::dontwait)) continue;
        answer(rep, request);
      } catch (const zmq::error_t& e) {
        if (e.num() == ETERM) return;  // the context is going: nothing left to guard
      }
    }
  }

  // Request: version, request id, domain, address, routing id, mechanism, credentials...
  void answer(zmq::socket_t& rep, const std::vector<zmq::message_t>& request) {
    std::string requestId, code = "400", text = "malformed ZAP request";
    if (request.size() >= 6) requestId = request[1].to_string();
    if (request.size() >= 6 && request[0].to_string() == "1.0") {
      const std::string domain = request[2].to_string(), mechanism = request[5].to_string();
      std::lock_guard lock(mutex);
      auto it = allowed.find(domain);
      if (mechanism != "CURVE" || request.size() != 7 || request[6].size() != 32) {
        text = "only CURVE clients are admitted";
      } else if (it == allowed.end()) {
        text = "unknown domain";
      } else if (it->second.count(request[6].to_string())) {
        code = "200";
        text = "OK";
      } else {
        text = "key not allowed";
      }
      if (code != "200") ++refusedCount[domain];
    }
    const std::string reply[] = {"1.0", requestId, code, text, code == "200" ? "viewer" : "", ""};
    for (std::size_t i = 0; i < 6; ++i)
      rep.send(zmq::buffer(reply[i]), i + 1 < 6 ? zmq::send_flags::sndmore : zmq::send_flags::none);
  }
};

ZapHandler& ZapHandler::instance() {
  // Made after the context (its constructor uses it), so destroyed before it: the socket is closed
  // before the context waits for every socket at exit.
  static ZapHandler handler;
  return handler;
}

ZapHandler::ZapHandler() : m_impl(new Impl) {
  zmqContext();
  std::promise<void> bound;
  auto ready = bound.get_future();
  m_impl->thread = std::thread([this, &bound] { m_impl->run(bound); });
  try {
    ready.get();
  } catch (...) {
    m_impl->thread.join();
    delete m_impl;
    throw;
  }
}

ZapHandler::~ZapHandler() {
  m_impl->stop.store(true);
  m_impl->thread.join();
  delete m_impl;
}

void ZapHandler::allow(const std::string& domain, const std::vector<std::string>& publicKeys) {
  std::set<std::string> keys;
  for (const std::string& k : publicKeys) {
    std::uint8_t raw[32];
    if (k.size() == 40 && zmq_z85_decode(raw, k.c_str())) keys.insert(std::string(reinterpret_cast<char*>(raw), 32));
  }
  std::lock_guard lock(m_impl->mutex);
  m_impl->allowed[domain] = std::move(keys);
}

void ZapHandler::forget(const std::string& domain) {
  std::lock_guard lock(m_impl->mutex);
  m_impl->allowed.erase(domain);
}

std::uint64_t ZapHandler::refused(const std::string& domain) const {
  std::lock_guard lock(m_impl->mutex);
  auto it = m_impl->refusedCount.find(domain);
  return it == m_impl->refusedCount.end() ? 0 : it->second;
}

std::string ZapHandler::newDomain() {
  static std::atomic<std::uint64_t> next{1};
  return "tilecast-" + std::to_string(next.fetch_add(1));
}

}  // namespace tilecast::transport
