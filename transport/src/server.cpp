#include "tilecast/transport/server.hpp"

#include <cerrno>
#include <chrono>
#include <mutex>

#include <nlohmann/json.hpp>
#include <zmq.hpp>
#include <zmq_addon.hpp>

#include "viewer_requests.hpp"
#include "zmq_context.hpp"

namespace tilecast::transport {

namespace {

using nlohmann::json;

// A control request that cannot be served; its message goes back as an error reply.
class RequestError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

std::string pubEndpointFor(const std::string& control, const std::string& explicitPub) {
  if (!explicitPub.empty()) return explicitPub;
  auto colon = control.rfind(':');
  if (colon == std::string::npos) throw std::runtime_error("server: cannot derive a tile endpoint from " + control);
  std::string port = control.substr(colon + 1);
  if (port == "*") return control.substr(0, colon + 1) + "*";
  return control.substr(0, colon + 1) + std::to_string(std::stoi(port) + 1);
}

Vec3 vec3(const json& j, const char* field) {
  if (!j.is_array() || j.size() != 3 || !j[0].is_number() || !j[1].is_number() || !j[2].is_number())
    throw RequestError(std::string("field '") + field + "': expected [x, y, z]");
  return {j[0].get<double>(), j[1].get<double>(), j[2].get<double>()};
}

double number(const json& req, const char* field, double current) {
  if (!req.contains(field)) return current;
  if (!req[field].is_number()) throw RequestError(std::string("field '") + field + "': expected a number");
  double v = req[field].get<double>();
  if (!std::isfinite(v)) throw RequestError(std::string("field '") + field + "': must be finite");
  return v;
}

}  // namespace

struct Server::Impl {
  ServerOptions options;
  std::shared_ptr<Publisher> publisher;
  Engine engine;
  zmq::socket_t control;
  std::string controlEndpoint;
  std::atomic<bool> stopping{false};

  // Frame state, touched by the serving thread only.
  FrameRequest request;
  double azimuth, elevation, zoom;
  bool lookAtCamera = false;
  RenderHandle current;

  mutable std::mutex statsMutex;
  ServerStats stats;

  Impl(Scene scene, ServerOptions o)
      : options(std::move(o)),
        publisher(std::make_shared<Publisher>([&] {
          PublisherOptions p = options.publisher;
          p.endpoint = pubEndpointFor(options.controlEndpoint, options.pubEndpoint);
          return p;
        }())),
        engine(std::move(scene), EngineOptions{options.threads}),
        control(zmqContext(), zmq::socket_type::router),
        request(options.initial),
        azimuth(options.azimuthDeg), elevation(options.elevationDeg), zoom(options.zoom) {
    control.set(zmq::sockopt::linger, 0);
    control.set(zmq::sockopt::maxmsgsize, std::int64_t(options.maxControlBytes));
    // A client that vanished must not make replies pile up.
    control.set(zmq::sockopt::router_mandatory, false);
    try {
      control.bind(options.controlEndpoint);
    } catch (const zmq::error_t& e) {
      throw std::runtime_error("server: cannot bind " + options.controlEndpoint + ": " + e.what());
    }
    controlEndpoint = control.get(zmq::sockopt::last_endpoint);
    if (request.scene.empty()) request.scene = engine.scene();
    Field& primary = request.scene.primary();
    if (primary.transferFunction.colourPoints().empty()) primary.transferFunction = defaultTransferFunction(volume());
    request.camera = Camera::orbit(volume().grid(), azimuth, elevation, zoom);
    // Reject a bad initial request here, at start-up, where the caller can report it.
    validateRequest(request);
  }

  // The volume the camera frames and the transfer-function requests classify: the primary field's.
  const Volume& volume() const { return *engine.scene().primary().volume; }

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
    ++request.epoch;
    publisher->beginFrame(request.epoch, request.size.width, request.size.height, request.refinement);
    current = engine.render(request, publisher);  // cancels the frame in flight
    std::lock_guard lock(statsMutex);
    stats.epoch = request.epoch;
    ++stats.frames;
  }

  void applyCamera(const json& req) {
    if (req.contains("eye") || req.contains("lookAt")) {
      Vec3 eye = vec3(req.value("eye", json()), "eye"), at = vec3(req.value("lookAt", json()), "lookAt");
      Vec3 up = req.contains("up") ? vec3(req["up"], "up") : volume().grid().upDirection();
      try {
        request.camera = Camera::lookAtCamera(eye, at, up, request.camera.projection, request.camera.fovYDeg);
      } catch (const std::invalid_argument& e) {
        throw RequestError(e.what());
      }
      lookAtCamera = true;
    } else {
      double az = number(req, "azimuth", azimuth), el = number(req, "elevation", elevation), z = number(req, "zoom", zoom);
      Projection p = req.value("ortho", request.camera.projection == Projection::Orthographic)
                         ? Projection::Orthographic
                         : Projection::Perspective;
      try {
        request.camera = Camera::orbit(volume().grid(), az, el, z, p);
      } catch (const std::invalid_argument& e) {
        throw RequestError(e.what());
      }
      azimuth = az;
      elevation = el;
      zoom = z;
      lookAtCamera = false;
    }
  }

  void applyTransferFunction(const json& req) {
    TransferFunction& tf = request.scene.primary().transferFunction;
    try {
      if (req.contains("preset") && req["preset"].is_string())
        tf = presetTransferFunction(req["preset"].get<std::string>(), volume().range(), guessHuOffset(volume()));
      else if (req.contains("tf") && req["tf"].is_object())
        tf = parseTransferFunction(req["tf"].dump(), volume().range(), "tf");
      else
        throw RequestError("set_transfer_function needs 'preset' (a name) or 'tf' (an object)");
    } catch (const TransferFunctionError& e) {
      throw RequestError(e.what());
    }
  }

  void applyParams(const json& req) {
    FrameRequest next = request;
    RenderSettings& s = next.settings;
    if (req.contains("mode")) {
      if (!req["mode"].is_string()) throw RequestError("field 'mode': expected a string");
      try {
        s.mode = parseBlendMode(req["mode"].get<std::string>());
      } catch (const std::invalid_argument& e) {
        throw RequestError(std::string("field 'mode': ") + e.what());
      }
    }
    s.isoValue = number(req, "iso", s.isoValue);
    s.stepMm = number(req, "stepMm", s.stepMm);
    s.ertAlpha = number(req, "ert", s.ertAlpha);
    s.qualityDb = number(req, "quality", s.qualityDb);
    auto flag = [&](const char* field, bool& target) {
      if (!req.contains(field)) return;
      if (!req[field].is_boolean()) throw RequestError(std::string("field '") + field + "': expected true or false");
      target = req[field].get<bool>();
    };
    flag("shade", s.shade);
    flag("preintegrate", s.preIntegrate);
    flag("skip", s.skipEmptySpace);
    if (req.contains("background")) s.background = vec3(req["background"], "background");
    double w = number(req, "width", next.size.width), h = number(req, "height", next.size.height);
    if (w < 1 || h < 1 || w > 4096 || h > 4096 || w != std::floor(w) || h != std::floor(h))
      throw RequestError("fields 'width'/'height': expected integers in 1..4096");
    next.size = {int(w), int(h)};
    if (req.contains("levels")) {
      double l = number(req, "levels", 0);
      if (l < 1 || l > 8 || l != std::floor(l)) throw RequestError("field 'levels': expected an integer in 1..8");
      next.refinement = Refinement::fromLevels(int(l));
    }
    if (req.contains("scheduler")) {
      if (!req["scheduler"].is_string()) throw RequestError("field 'scheduler': expected a string");
      try {
        next.scheduler = parseScheduler(req["scheduler"].get<std::string>());
      } catch (const std::invalid_argument& e) {
        throw RequestError(e.what());
      }
    }
    try {
      applyTileAndLight(req, next);  // the viewer's additions (viewer_requests.cpp)
      validateRequest(next);
    } catch (const std::invalid_argument& e) {
      throw RequestError(e.what());
    }
    request = next;
  }

  // Serves one request; returns the reply frames and whether the frame must be re-rendered.
  // `id` is the request's "id", echoed in the reply so clients can match replies to requests.
  std::vector<zmq::message_t> handle(const std::string& body, bool& changed, json& id) {
    std::vector<zmq::message_t> reply;
    json req;
    try {
      req = json::parse(body);
    } catch (const json::parse_error&) {
      throw RequestError("not valid JSON");
    }
    if (req.is_object() && req.contains("id") && (req["id"].is_number() || req["id"].is_string())) id = req["id"];
    auto jsonReply = [&](json j) {
      if (!id.is_null()) j["id"] = id;
      reply.emplace_back(j.dump());
    };
    if (!req.is_object() || !req.contains("type") || !req["type"].is_string())
      throw RequestError("expected a JSON object with a string field 'type'");
    const std::string type = req["type"].get<std::string>();
    const FrameRequest before = request;
    if (type == "hello") {
      json w = frameJson();
      w["type"] = "welcome";
      w["version"] = kVersion;
      w["pub"] = publisher->endpoint();
      jsonReply(w);
    } else if (type == "set_camera" || type == "set_transfer_function" || type == "set_params") {
      try {
        if (type == "set_camera") applyCamera(req);
        else if (type == "set_transfer_function") applyTransferFunction(req);
        else applyParams(req);
      } catch (...) {
        request = before;
        throw;
      }
      changed = true;
      // The frame that will show this is the next epoch (all coalesced requests share it).
      jsonReply({{"type", "ok"}, {"epoch", request.epoch + 1}});
    } else if (type == "snapshot") {
      Publisher::Snapshot snap = publisher->snapshot();
      jsonReply({{"type", "snapshot"}, {"epoch", snap.epoch}, {"sequence", snap.sequence}, {"parts", snap.messages.size()}});
      for (auto& m : snap.messages) reply.emplace_back(m.data(), m.size());
    } else if (type == "histogram") {
      try {
        jsonReply(histogramReply(volume(), request, req));
      } catch (const std::invalid_argument& e) {
        throw RequestError(e.what());
      }
    } else if (type == "frame_stats") {
      jsonReply(frameStatsReply(current));  // viewer_requests.cpp
    } else if (type == "bye") {
      jsonReply({{"type", "bye"}});
    } else {
      throw RequestError("unknown request type '" + type + "'");
    }
    return reply;
  }

  void serve() {
    startFrame();
    while (!stopping.load()) {
      zmq::pollitem_t items[] = {{control.handle(), 0, ZMQ_POLLIN, 0}};
      try {
        zmq::poll(items, 1, std::chrono::milliseconds(20));
      } catch (const zmq::error_t& e) {
        if (e.num() == EINTR) continue;  // a signal (e.g. the one that stops us): look at the flag
        throw;
      }
      if (!(items[0].revents & ZMQ_POLLIN)) continue;
      // Take every waiting request before rendering: a burst of camera updates renders once.
      bool changed = false;
      std::vector<zmq::message_t> frames;
      while (zmq::recv_multipart(control, std::back_inserter(frames), zmq::recv_flags::dontwait)) {
        // ROUTER: [identity, (empty delimiter from REQ), body]
        std::vector<zmq::message_t> reply;
        if (frames.size() < 2 || frames.size() > 3 || (frames.size() == 3 && frames[1].size() != 0)) {
          countRequest(true);
          frames.clear();
          continue;  // not a request this protocol knows: nothing sensible to answer
        }
        const bool withDelimiter = frames.size() == 3;
        json id;
        try {
          reply = handle(frames.back().to_string(), changed, id);
          countRequest(false);
        } catch (const RequestError& e) {
          reply.clear();
          json error = {{"type", "error"}, {"message", e.what()}};
          if (!id.is_null()) error["id"] = id;
          reply.emplace_back(error.dump());
          countRequest(true);
        }
        control.send(frames[0], zmq::send_flags::sndmore | zmq::send_flags::dontwait);
        if (withDelimiter) control.send(zmq::message_t(), zmq::send_flags::sndmore | zmq::send_flags::dontwait);
        for (std::size_t i = 0; i < reply.size(); ++i)
          control.send(reply[i], i + 1 < reply.size() ? zmq::send_flags::sndmore | zmq::send_flags::dontwait
                                                       : zmq::send_flags::dontwait);
        frames.clear();
      }
      if (changed) startFrame();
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
std::string Server::pubEndpoint() const { return m_impl->publisher->endpoint(); }
void Server::run() { m_impl->serve(); }
void Server::stop() { m_impl->stopping.store(true); }
ServerStats Server::stats() const {
  std::lock_guard lock(m_impl->statsMutex);
  return m_impl->stats;
}

}  // namespace tilecast::transport
