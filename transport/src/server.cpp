#include "tilecast/transport/server.hpp"

#include <atomic>
#include <cerrno>
#include <charconv>
#include <chrono>
#include <cstring>
#include <deque>
#include <map>
#include <mutex>

#include <nlohmann/json.hpp>
#include <zmq.hpp>
#include <zmq_addon.hpp>

#include "viewer_requests.hpp"
#include "wake_pipe.hpp"
#include "zap.hpp"
#include "zmq_context.hpp"

namespace tilecast::transport {

namespace {

using nlohmann::json;
using Clock = std::chrono::steady_clock;

// A control request that cannot be served; its message goes back as an error reply.
class RequestError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

std::string pubEndpointFor(const std::string& control, const std::string& explicitPub) {
  if (!explicitPub.empty()) return explicitPub;
  const auto colon = control.rfind(':');
  if (colon == std::string::npos) throw std::invalid_argument("server: cannot derive a tile endpoint from " + control);
  const std::string port = control.substr(colon + 1);
  if (port == "*") return control.substr(0, colon + 1) + "*";
  int p = 0;
  auto [end, ec] = std::from_chars(port.data(), port.data() + port.size(), p);
  if (ec != std::errc() || end != port.data() + port.size() || p < 1 || p >= 65535)
    throw std::invalid_argument("server: the control endpoint " + control + " has no port the tile port can follow");
  return control.substr(0, colon + 1) + std::to_string(p + 1);
}

// The options with the tile endpoint derived, the security rules applied and the allow list
// registered: all before anything binds, so a refused configuration never listens, not even for a
// moment, and no connection is ever accepted before its key can be checked. `allowedKeys` is set
// to the size of the allow list.
ServerOptions checkedOptions(ServerOptions o, std::size_t& allowedKeys) {
  o.publisher.endpoint = pubEndpointFor(o.controlEndpoint, o.pubEndpoint);
  for (const std::string& e : {o.controlEndpoint, o.publisher.endpoint})
    if (!o.curve && !o.insecure && !isLoopbackEndpoint(e))
      throw std::invalid_argument("server: " + e +
                                  " is not a loopback address, and without CURVE anyone who reaches it can drive "
                                  "the server; give a key and an allow list (tilecast serve --key --allow), or "
                                  "accept that (--insecure)");
  advertisedEndpoint(o.publisher.endpoint, o.advertiseHost);  // throws for a wildcard without a host
  if (o.curve) {
    if (o.curve->key.secretKey.empty())
      throw std::invalid_argument("server: the CURVE key has no secret key (give the .key file, not the .pub)");
    o.publisher.curveSecretKey = o.curve->key.secretKey;
    o.publisher.zapDomain = ZapHandler::newDomain();
    std::vector<std::string> keys;
    try {
      keys = readAllowedKeys(o.curve->allowDirectory);
    } catch (const std::exception& e) {
      throw std::invalid_argument(std::string("server: the allow list: ") + e.what());
    }
    ZapHandler::instance().allow(o.publisher.zapDomain, keys);
    allowedKeys = keys.size();
  }
  return o;
}

std::atomic<std::uint64_t> gMonitors{0};

}  // namespace

struct Server::Impl {
  std::size_t allowedKeys = 0;  // first: checkedOptions() sets it
  ServerOptions options;
  std::string advertisedPub;
  // Written by the publisher's thread after each publication, read by the serving loop's poll:
  // a parked fetch is answered as soon as its tiles exist. Made before the publisher starts.
  std::shared_ptr<WakePipe> wakePipe = std::make_shared<WakePipe>("server");

  static PublisherOptions withWake(PublisherOptions p, std::shared_ptr<WakePipe> pipe) {
    auto previous = std::move(p.onPublished);
    p.onPublished = [pipe = std::move(pipe), previous] {
      pipe->wake();
      if (previous) previous();
    };
    return p;
  }

  std::shared_ptr<Publisher> publisher;
  Engine engine;
  zmq::socket_t control, monitor;
  // Stops control's monitor before either socket closes. ZeroMQ's I/O thread sends monitor events
  // blocking: one sent after the reading end (monitor) has closed, such as a viewer's disconnection
  // while the server closes, would stall that thread and with it every socket of the context.
  struct MonitorStop {
    zmq::socket_t& monitored;
    ~MonitorStop() { zmq_socket_monitor(monitored.handle(), nullptr, 0); }
  } monitorStop{control};
  std::string controlEndpoint;
  std::atomic<bool> stopping{false}, reloadRequested{false};

  // Frame state, touched by the serving thread only.
  FrameParameters params;
  FrameRequest request;
  RenderHandle current;
  std::uint64_t reportEpoch = 0;  // the frame whose report is due, 0: none
  PublisherStats reportBase;      // the publisher's counters when that frame started
  int viewers = 0;

  mutable std::mutex statsMutex;
  ServerStats stats;

  // The per-viewer path: per control connection (its ROUTER identity), what fetch has sent it of
  // the newest frame, and its fetch requests waiting for tiles (waitMs), oldest first.
  struct ParkedFetch {
    zmq::message_t identity;
    bool withDelimiter = false;
    json id;
    std::size_t credit = 0;
    Clock::time_point since, deadline;
  };
  struct Fetcher {
    Publisher::FetchCursor cursor;
    std::deque<ParkedFetch> parked;
    std::uint64_t lastUse = 0;
    std::uint64_t version = 0;  // the publisher's when the oldest parked request last looked
  };
  std::map<std::string, Fetcher> fetchers;
  std::uint64_t fetchUses = 0;
  // Connections remembered (least recently used go): 1024, fewer for frames of very many tiles,
  // so that the cursors (a byte per tile each) stay within 256 MiB.
  static constexpr std::size_t kMaxFetchers = 1024, kFetchCursorBudget = 256u << 20;
  static constexpr std::size_t kMaxParkedPerViewer = 4;

  Impl(Scene scene, ServerOptions o)
      : options(checkedOptions(std::move(o), allowedKeys)),
        publisher(std::make_shared<Publisher>(withWake(options.publisher, wakePipe))),
        engine(std::move(scene), EngineOptions{options.threads}),
        control(zmqContext(), zmq::socket_type::router),
        monitor(zmqContext(), zmq::socket_type::pair),
        params(options.initial) {
    control.set(zmq::sockopt::linger, 0);
    control.set(zmq::sockopt::maxmsgsize, std::int64_t(options.maxControlBytes));
    // A client that vanished must not make replies pile up.
    control.set(zmq::sockopt::router_mandatory, false);
    if (options.curve) {
      control.set(zmq::sockopt::curve_server, true);
      control.set(zmq::sockopt::curve_secretkey, options.curve->key.secretKey);
      control.set(zmq::sockopt::zap_domain, options.publisher.zapDomain);
    }
    // Connections come and go on the control socket: that is how many viewers there are.
    const std::string monitorEndpoint = "inproc://tilecast-monitor-" + std::to_string(++gMonitors);
    if (zmq_socket_monitor(control.handle(), monitorEndpoint.c_str(), ZMQ_EVENT_ACCEPTED | ZMQ_EVENT_DISCONNECTED) == 0)
      monitor.connect(monitorEndpoint);
    try {
      control.bind(options.controlEndpoint);
    } catch (const zmq::error_t& e) {
      throw std::runtime_error("server: cannot bind the control endpoint " + options.controlEndpoint + ": " + e.what());
    }
    controlEndpoint = control.get(zmq::sockopt::last_endpoint);
    advertisedPub = advertisedEndpoint(publisher->endpoint(), options.advertiseHost);
    stats.allowedKeys = allowedKeys;
    // Reject a bad initial frame here, at start-up, where the caller can report it.
    request = makeFrameRequest(params, engine.scene());
    validateRequest(request);
  }

  ~Impl() {
    if (options.curve) ZapHandler::instance().forget(options.publisher.zapDomain);
  }

  void loadAllowList() {
    std::vector<std::string> keys;
    try {
      keys = readAllowedKeys(options.curve->allowDirectory);
    } catch (const std::exception& e) {
      throw std::invalid_argument(std::string("server: the allow list: ") + e.what());
    }
    ZapHandler::instance().allow(options.publisher.zapDomain, keys);
    allowedKeys = keys.size();
    std::lock_guard lock(statsMutex);
    stats.allowedKeys = allowedKeys;
  }

  void reloadAllowList() {
    try {
      loadAllowList();
      notice("allow list reloaded: " + std::to_string(allowedKeys) + " keys from " +
             options.curve->allowDirectory.string());
    } catch (const std::exception& e) {
      notice(std::string("allow list not reloaded, the old one stays: ") + e.what());
    }
  }

  const Volume& volume() const { return *engine.scene().primary().volume; }

  void notice(const std::string& text) {
    if (options.onNotice) options.onNotice(text);
  }

  json frameJson() const {
    return {{"epoch", request.epoch},
            {"width", request.size.width},
            {"height", request.size.height},
            {"levels", request.refinement.levels},
            {"tileSize", request.refinement.tileSize},
            {"format", options.publisher.encode.format == PixelFormat::Rgba8 ? "rgba8" : "rgba32f"},
            {"codec", toString(options.publisher.encode.codec)}};
  }

  void startFrame() {
    if (reportEpoch) report(true);
    ++request.epoch;
    publisher->beginFrame(request.epoch, request.size.width, request.size.height, request.refinement);
    reportBase = publisher->stats();
    current = engine.render(request, publisher);  // cancels the frame in flight
    reportEpoch = request.epoch;
    std::lock_guard lock(statsMutex);
    stats.epoch = request.epoch;
    ++stats.frames;
  }

  // The report of the frame in reportEpoch: complete once the publisher has sent its last
  // tile-level, or cancelled by a newer one.
  void report(bool cancelled) {
    const PublisherStats now = publisher->stats();
    if (options.onFrame) {
      ServerFrameReport r;
      r.epoch = reportEpoch;
      r.width = request.size.width;
      r.height = request.size.height;
      current.waitForMs(cancelled ? 0 : 1000);  // done by now; the stats are final when it is
      r.renderMs = current.stats().totalMs;
      r.bytes = now.bytes - reportBase.bytes;
      r.messages = now.messages - reportBase.messages;
      r.viewers = viewers;
      r.cancelled = cancelled;
      options.onFrame(r);
    }
    reportEpoch = 0;
  }

  // One set_* request applied to a copy of the state; the state changes only if all of it holds.
  void applyRequest(const std::string& body, ParameterRequest kind) {
    try {
      const ParameterSet given = ParameterSet::fromJson(body, kind);
      FrameParameters next = params;
      applyParameters(given, next);
      FrameRequest r = makeFrameRequest(next, engine.scene());
      r.epoch = request.epoch;
      validateRequest(r);
      params = next;
      request = std::move(r);
    } catch (const std::invalid_argument& e) {  // ParameterError too
      throw RequestError(e.what());
    }
  }

  // Only `allowed` fields besides type and id.
  static void onlyFields(const json& req, std::initializer_list<const char*> allowed, const std::string& type) {
    for (auto it = req.begin(); it != req.end(); ++it) {
      if (it.key() == "type" || it.key() == "id") continue;
      bool known = false;
      for (const char* a : allowed) known |= it.key() == a;
      if (!known) throw RequestError(it.key() + ": not a field of " + type);
    }
  }

  // Serves one request; returns the reply frames and whether the frame must be re-rendered.
  // `id` is the request's "id", echoed in the reply so clients can match replies to requests.
  // A fetch that finds nothing to send and may wait is parked instead: `parked` is set, the
  // reply empty, and serveParked() answers it.
  std::vector<zmq::message_t> handle(const std::string& body, bool& changed, json& id, std::vector<zmq::message_t>& route,
                                     bool& parked) {
    std::vector<zmq::message_t> reply;
    try {
      checkJsonNesting(body);
    } catch (const ParameterError& e) {
      throw RequestError(e.what());
    }
    json req;
    try {
      req = json::parse(body);
    } catch (const json::exception& e) {
      const std::string what = e.what();
      const std::size_t end = what.find("] ");
      throw RequestError("request: not valid JSON (" + what.substr(end == std::string::npos ? 0 : end + 2, 120) + ")");
    }
    if (!req.is_object() || !req.contains("type") || !req["type"].is_string())
      throw RequestError("type: expected a JSON object with a string field 'type'");
    if (req.contains("id")) {
      if (!req["id"].is_number() && !req["id"].is_string()) throw RequestError("id: expected a number or a string");
      id = req["id"];
    }
    auto jsonReply = [&](json j) {
      if (!id.is_null()) j["id"] = id;
      reply.emplace_back(j.dump(-1, ' ', false, json::error_handler_t::replace));
    };
    const std::string type = req["type"].get<std::string>();
    if (type == "hello") {
      onlyFields(req, {"client", "version"}, type);
      if (req.contains("client") && !req["client"].is_string()) throw RequestError("client: expected a string");
      if (req.contains("version") && !(req["version"].is_number_unsigned() && req["version"] == kVersion))
        throw RequestError("version: this server speaks protocol version " + std::to_string(kVersion) +
                           ", the client " + req["version"].dump() + "; use a client and server of the same version");
      json w = frameJson();
      w["type"] = "welcome";
      w["version"] = kVersion;
      w["pub"] = advertisedPub;
      w["maxImageSide"] = kMaxImageSide;
      jsonReply(w);
    } else if (type == "set_camera" || type == "set_transfer_function" || type == "set_params") {
      applyRequest(body, type == "set_camera"             ? ParameterRequest::Camera
                         : type == "set_transfer_function" ? ParameterRequest::TransferFunction
                                                           : ParameterRequest::Params);
      changed = true;
      // The frame that will show this is the next epoch (all coalesced requests share it).
      jsonReply({{"type", "ok"}, {"epoch", request.epoch + 1}});
    } else if (type == "snapshot") {
      onlyFields(req, {}, type);
      Publisher::Snapshot snap = publisher->snapshot();
      jsonReply({{"type", "snapshot"}, {"epoch", snap.epoch}, {"sequence", snap.sequence}, {"parts", snap.messages.size()}});
      for (auto& m : snap.messages) reply.emplace_back(m.data(), m.size());
    } else if (type == "fetch") {
      onlyFields(req, {"credit", "waitMs", "restart", "skip"}, type);
      auto number = [&](const char* field, double lo, double hi, double fallback, bool integer) {
        if (!req.contains(field)) return fallback;
        const json& v = req[field];
        if (!(integer ? v.is_number_integer() : v.is_number()) || !(v.get<double>() >= lo && v.get<double>() <= hi))
          throw RequestError(std::string(field) + ": expected " + (integer ? "an integer" : "a number") + " in " +
                             json(lo).dump() + " … " + json(hi).dump() + ", got " + v.dump().substr(0, 40));
        return v.get<double>();
      };
      const auto credit =
          std::size_t(number("credit", double(kMinFetchCredit), double(kMaxFetchCredit), 64 * 1024, true));
      const double waitMs = number("waitMs", 0, kMaxFetchWaitMs, 0, false);
      if (req.contains("restart") && !req["restart"].is_boolean()) throw RequestError("restart: expected true or false");
      if (req.contains("skip") && !req["skip"].is_number_unsigned())
        throw RequestError("skip: expected an epoch (an integer >= 0)");
      Fetcher& f = fetcher(route[0].to_string());
      if (req.value("restart", false)) f.cursor = {};
      if (req.contains("skip")) publisher->skip(f.cursor, req["skip"].get<std::uint64_t>());
      if (!f.parked.empty()) {
        // Behind requests already waiting: answered after them, in order.
        park(f, route, id, credit, waitMs);
        parked = true;
        return reply;
      }
      f.version = publisher->version();
      Publisher::Fetched got = publisher->fetch(f.cursor, credit);
      if (got.messages.empty() && waitMs > 0) {  // nothing new yet (perhaps all of the frame sent)
        park(f, route, id, credit, waitMs);
        parked = true;
        return reply;
      }
      reply = fetchReply(got, id, 0);
    } else if (type == "probe") {
      onlyFields(req, {"bytes"}, type);
      const json& b = req.value("bytes", json(0));
      if (!b.is_number_unsigned() || b.get<std::uint64_t>() > kMaxProbeBytes)
        throw RequestError("bytes: expected an integer in 0 … " + std::to_string(kMaxProbeBytes) + ", got " + b.dump().substr(0, 40));
      jsonReply({{"type", "probe"}, {"padding", std::string(b.get<std::size_t>(), '.')}});
    } else if (type == "histogram") {
      onlyFields(req, {"bins"}, type);
      try {
        jsonReply(histogramReply(volume(), request, req));  // viewer_requests.cpp
      } catch (const std::invalid_argument& e) {
        throw RequestError(e.what());
      }
    } else if (type == "frame_stats") {
      onlyFields(req, {}, type);
      jsonReply(frameStatsReply(current));  // viewer_requests.cpp
    } else if (type == "bye") {
      onlyFields(req, {}, type);
      jsonReply({{"type", "bye"}});
    } else {
      throw RequestError("type: unknown request type '" + type.substr(0, 40) + "'");
    }
    return reply;
  }

  Fetcher& fetcher(const std::string& identity) {
    auto it = fetchers.find(identity);
    if (it == fetchers.end()) {
      const auto tiles = std::size_t(TileGrid(request.size.width, request.size.height, request.refinement.tileSize).count());
      const std::size_t capacity = std::clamp<std::size_t>(kFetchCursorBudget / std::max<std::size_t>(tiles, 1), 4, kMaxFetchers);
      while (fetchers.size() >= capacity) {  // forget the least recently used that waits for nothing
        auto oldest = fetchers.end();
        for (auto j = fetchers.begin(); j != fetchers.end(); ++j)
          if (j->second.parked.empty() && (oldest == fetchers.end() || j->second.lastUse < oldest->second.lastUse))
            oldest = j;
        if (oldest == fetchers.end()) break;
        fetchers.erase(oldest);
      }
      it = fetchers.emplace(identity, Fetcher{}).first;
    }
    it->second.lastUse = ++fetchUses;
    return it->second;
  }

  void park(Fetcher& f, std::vector<zmq::message_t>& route, const json& id, std::size_t credit, double waitMs) {
    if (f.parked.size() >= kMaxParkedPerViewer) answerParked(f, true);  // the oldest, with what there is
    ParkedFetch p;
    p.identity.copy(route[0]);
    p.withDelimiter = route.size() == 3;
    p.id = id;
    p.credit = credit;
    p.since = Clock::now();
    p.deadline = p.since + std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double, std::milli>(waitMs));
    f.parked.push_back(std::move(p));
  }

  static std::vector<zmq::message_t> fetchReply(const Publisher::Fetched& got, const json& id, double waitedMs) {
    std::vector<zmq::message_t> reply;
    json j = {{"type", "tiles"},          {"epoch", got.epoch},       {"parts", got.messages.size()},
              {"bytes", got.bytes},       {"complete", got.complete}, {"waitedMs", std::round(waitedMs * 10) / 10}};
    if (!id.is_null()) j["id"] = id;
    reply.emplace_back(j.dump());
    for (const auto& m : got.messages) reply.emplace_back(m.data(), m.size());
    return reply;
  }

  // Answers f's oldest parked fetch if it has tiles to take, or `now` (with whatever there is,
  // perhaps nothing); true if it did.
  bool answerParked(Fetcher& f, bool now) {
    ParkedFetch& p = f.parked.front();
    f.version = publisher->version();
    Publisher::Fetched got = publisher->fetch(f.cursor, p.credit);
    if (got.messages.empty() && !now) return false;
    std::vector<zmq::message_t> reply = fetchReply(got, p.id, std::chrono::duration<double, std::milli>(Clock::now() - p.since).count());
    sendTo(p.identity, p.withDelimiter, reply);
    f.parked.pop_front();
    return true;
  }

  // Parked fetches whose tiles have come (the publisher moved on) or whose wait is over.
  void serveParked() {
    const std::uint64_t version = publisher->version();
    const auto now = Clock::now();
    for (auto& [identity, f] : fetchers)
      while (!f.parked.empty()) {
        const bool expired = now >= f.parked.front().deadline;
        if (!expired && f.version == version) break;
        if (!answerParked(f, expired)) break;
      }
  }

  bool anyParked() const {
    for (const auto& [identity, f] : fetchers)
      if (!f.parked.empty()) return true;
    return false;
  }

  void sendTo(zmq::message_t& identity, bool withDelimiter, std::vector<zmq::message_t>& reply) {
    control.send(identity, zmq::send_flags::sndmore | zmq::send_flags::dontwait);
    if (withDelimiter) control.send(zmq::message_t(), zmq::send_flags::sndmore | zmq::send_flags::dontwait);
    for (std::size_t i = 0; i < reply.size(); ++i)
      control.send(reply[i], i + 1 < reply.size() ? zmq::send_flags::sndmore | zmq::send_flags::dontwait
                                                   : zmq::send_flags::dontwait);
  }

  void sendReply(std::vector<zmq::message_t>& frames, std::vector<zmq::message_t>& reply) {
    const bool withDelimiter = frames.size() == 3;  // from a REQ socket
    control.send(frames[0], zmq::send_flags::sndmore | zmq::send_flags::dontwait);
    if (withDelimiter) control.send(zmq::message_t(), zmq::send_flags::sndmore | zmq::send_flags::dontwait);
    for (std::size_t i = 0; i < reply.size(); ++i)
      control.send(reply[i], i + 1 < reply.size() ? zmq::send_flags::sndmore | zmq::send_flags::dontwait
                                                   : zmq::send_flags::dontwait);
  }

  // Takes every waiting request before rendering: a burst of camera updates renders once.
  void serveRequests() {
    bool changed = false;
    std::vector<zmq::message_t> frames;
    while (zmq::recv_multipart(control, std::back_inserter(frames), zmq::recv_flags::dontwait)) {
      // ROUTER: [identity, (empty delimiter from REQ), body]
      if (frames.size() < 2 || frames.size() > 3 || (frames.size() == 3 && frames[1].size() != 0)) {
        countRequest(true);
        frames.clear();
        continue;  // not a request this protocol knows: nothing sensible to answer
      }
      json id;
      std::vector<zmq::message_t> reply;
      std::string error;
      bool parked = false;
      try {
        reply = handle(frames.back().to_string(), changed, id, frames, parked);
      } catch (const RequestError& e) {
        error = e.what();
      } catch (const std::exception& e) {
        // Whatever went wrong is this request's problem, never the other viewers': answer, go on.
        error = std::string("internal error serving the request: ") + e.what();
      }
      if (!error.empty()) {
        reply.clear();
        json j = {{"type", "error"}, {"message", error}};
        if (!id.is_null()) j["id"] = id;
        reply.emplace_back(j.dump(-1, ' ', false, json::error_handler_t::replace));
      }
      countRequest(!error.empty());
      if (!parked || !error.empty()) sendReply(frames, reply);
      frames.clear();
    }
    if (changed) startFrame();
  }

  void readMonitor() {
    std::vector<zmq::message_t> event;
    while (zmq::recv_multipart(monitor, std::back_inserter(event), zmq::recv_flags::dontwait)) {
      if (!event.empty() && event[0].size() >= 2) {
        std::uint16_t kind;
        std::memcpy(&kind, event[0].data(), 2);
        if (kind == ZMQ_EVENT_ACCEPTED) ++viewers;
        if (kind == ZMQ_EVENT_DISCONNECTED && viewers > 0) --viewers;
      }
      event.clear();
    }
    std::lock_guard lock(statsMutex);
    stats.viewers = viewers;
  }

  // Refusals happen on the ZAP handler's thread, with no event on our sockets: read each turn.
  void readRefused() {
    if (!options.curve) return;
    const std::uint64_t refused = ZapHandler::instance().refused(options.publisher.zapDomain);
    std::lock_guard lock(statsMutex);
    stats.refused = refused;
  }

  void serve() {
    startFrame();
    while (!stopping.load()) {
      // The wake pipe only matters while fetches wait for tiles; their waits end within 20 ms.
      const bool parked = anyParked();
      zmq::pollitem_t items[] = {{control.handle(), 0, ZMQ_POLLIN, 0},
                                 {monitor.handle(), 0, ZMQ_POLLIN, 0},
                                 {nullptr, wakePipe->fd[0], ZMQ_POLLIN, 0}};
      try {
        zmq::poll(items, parked ? 3 : 2, std::chrono::milliseconds(20));
      } catch (const zmq::error_t& e) {
        if (e.num() == EINTR) continue;  // a signal (e.g. the one that stops us): look at the flags
        throw;
      }
      if (reloadRequested.exchange(false) && options.curve) reloadAllowList();
      if (items[1].revents & ZMQ_POLLIN) readMonitor();
      readRefused();
      if (items[0].revents & ZMQ_POLLIN) serveRequests();
      if (parked && (items[2].revents & ZMQ_POLLIN)) wakePipe->drain();
      serveParked();
      if (reportEpoch && publisher->stats().completeEpoch >= reportEpoch) report(false);
    }
    engine.cancel();
  }

  void countRequest(bool error) {
    std::lock_guard lock(statsMutex);
    ++stats.requests;
    if (error) ++stats.errors;
  }
};

Server::Server(Scene scene, ServerOptions options)
    : m_impl(std::make_unique<Impl>(std::move(scene), std::move(options))) {}
Server::~Server() = default;
std::string Server::controlEndpoint() const { return m_impl->controlEndpoint; }
std::string Server::pubEndpoint() const { return m_impl->advertisedPub; }
void Server::run() { m_impl->serve(); }
void Server::stop() { m_impl->stopping.store(true); }
void Server::reloadAllowList() { m_impl->reloadRequested.store(true); }
ServerStats Server::stats() const {
  std::lock_guard lock(m_impl->statsMutex);
  return m_impl->stats;
}

}  // namespace tilecast::transport
