#include "server_link.hpp"

#include <algorithm>
#include <atomic>
#include <condition_variable>
#include <deque>
#include <iterator>
#include <mutex>
#include <thread>

#include "tilecast/parameters.hpp"
#include "tilecast/transport/subscriber.hpp"

namespace tilecast::viewer {

namespace {

using nlohmann::json;

// Whether a waiting set_params can absorb a newer one and mean what the two would in turn. The
// server refuses a parameter without a meaning in the request's mode (parameters.hpp), so a
// newer mode must not be merged into fields that only the older mode uses (shade, then mip).
bool mergeable(const json& older, const json& newer) {
  if (!newer.contains("mode") || !newer["mode"].is_string()) return true;
  BlendMode mode;
  try {
    mode = parseBlendMode(newer["mode"].get<std::string>());
  } catch (const std::invalid_argument&) {
    return true;  // the server names the bad mode either way
  }
  for (const auto& [key, value] : older.items()) {
    const ParameterDescription* p = findParameter(key);
    if (p && !(p->modes & modeBit(mode))) return false;
  }
  return true;
}

// A newer set_params' fields over a waiting one's. `levels` or `tile` alone sets the refinement
// whole (a tile size alone implies its levels, and levels alone their tile), so the other one
// waiting goes: otherwise the two would have to agree.
void mergeParams(json& older, const json& newer) {
  if (newer.contains("tile") != newer.contains("levels")) {
    older.erase("tile");
    older.erase("levels");
  }
  for (const auto& [key, value] : newer.items()) older[key] = value;
}

struct Outgoing {
  std::vector<json> requests;  // sent one after the other
  Clock::time_point eventTime;
  std::string kind;  // "camera", "set_params", "set_transfer_function", or "" (never merged)
  std::uint64_t ticket = 0;
};

std::chrono::duration<double, std::milli> ms(double v) { return std::chrono::duration<double, std::milli>(v); }

}  // namespace

struct ServerLink::Impl {
  LinkOptions options;
  mutable std::mutex mutex;
  std::condition_variable wakeLink;
  std::deque<Outgoing> outbox;
  std::vector<LinkEvent> inbox;
  std::string status;
  bool stopping = false, isConnected = false, inFlight = false;
  std::uint64_t nextTicket = 1;

  // Link-thread state.
  std::unique_ptr<transport::Subscriber> sub;
  std::uint64_t generation = 0;
  std::atomic<std::uint64_t> newestEpoch{0};  // of this connection, from the stream and replies
  Clock::time_point lastContact = Clock::now();
  std::thread thread;

  explicit Impl(LinkOptions o) : options(std::move(o)) {
    status = "connecting to " + options.endpoint;
    thread = std::thread([this] { run(); });
  }

  ~Impl() {
    {
      std::lock_guard lock(mutex);
      stopping = true;
    }
    wakeLink.notify_all();
    thread.join();
  }

  static LinkEvent note(LinkEvent::Kind kind, std::uint64_t gen, std::string text) {
    LinkEvent e;
    e.kind = kind;
    e.generation = gen;
    e.text = std::move(text);
    return e;
  }

  void post(LinkEvent e) {
    {
      std::lock_guard lock(mutex);
      inbox.push_back(std::move(e));
    }
    if (options.wake) options.wake();
  }

  void setStatus(const std::string& text, bool connected) {
    std::lock_guard lock(mutex);
    status = text;
    isConnected = connected;
  }

  std::uint64_t queue(Outgoing o) {
    std::uint64_t ticket;
    {
      std::lock_guard lock(mutex);
      ticket = o.ticket = nextTicket++;
      // The newest waiting item of the same kind (set_params may wait twice, see mergeable).
      auto last = std::find_if(outbox.rbegin(), outbox.rend(), [&](const Outgoing& w) { return !o.kind.empty() && w.kind == o.kind; });
      auto same = last == outbox.rend() ? outbox.end() : std::prev(last.base());
      if (same == outbox.end() || (o.kind == "set_params" && !mergeable(same->requests[0], o.requests[0]))) {
        outbox.push_back(std::move(o));
      } else if (o.kind == "set_params") {
        mergeParams(same->requests[0], o.requests[0]);
        same->eventTime = o.eventTime;
        same->ticket = o.ticket;
      } else {
        *same = std::move(o);
      }
    }
    wakeLink.notify_all();
    return ticket;
  }

  bool connect() {
    transport::SubscriberOptions so;
    so.controlEndpoint = options.endpoint;
    so.clientName = options.clientName;
    so.receiveHighWaterMark = options.receiveHighWaterMark;
    so.delivery = options.delivery;
    so.connectTimeoutMs = options.connectTimeoutMs;
    so.curve = options.curve;
    const std::uint64_t gen = generation + 1;
    so.onMessage = [this, gen](const transport::Message& m, bool fromSnapshot, std::size_t bytes) {
      newestEpoch.store(std::max(newestEpoch.load(), m.header.epoch));
      LinkEvent e;
      e.generation = gen;
      e.message = m;
      e.fromSnapshot = fromSnapshot;
      e.wireBytes = bytes;
      post(std::move(e));
    };
    try {
      newestEpoch.store(0);
      sub = std::make_unique<transport::Subscriber>(so);
    } catch (const std::exception& e) {
      setStatus("cannot reach " + options.endpoint + " (" + e.what() + "); retrying every " +
                    std::to_string(int(options.retryMs / 1000 + 0.5)) + " s",
                false);
      return false;
    }
    generation = gen;
    LinkEvent c;
    c.kind = LinkEvent::Kind::Connected;
    c.generation = gen;
    c.text = sub->welcome();
    try {
      c.volume = parseVolumeInfo(json::parse(sub->request(json({{"type", "histogram"}}).dump(), options.requestTimeoutMs)));
    } catch (const std::exception& e) {
      post(note(LinkEvent::Kind::Error, gen, std::string("no volume description from the server: ") + e.what()));
    }
    // The status first: the event wakes the caller, who must then see the link connected (all of
    // a small frame's messages may have come already, and no later event would wake it again).
    setStatus("connected to " + options.endpoint, true);
    lastContact = Clock::now();
    post(std::move(c));
    return true;
  }

  void disconnect(const std::string& why) {
    sub.reset();
    setStatus(why + "; reconnecting", false);
    post(note(LinkEvent::Kind::Disconnected, generation, why));
  }

  enum class Sent { Ok, Lost, Restarted };

  // Sends one queued item's requests in order.
  Sent deliver(Outgoing& o) {
    for (std::size_t i = 0; i < o.requests.size(); ++i) {
      const json& r = o.requests[i];
      const std::uint64_t ticket = i + 1 == o.requests.size() ? o.ticket : 0;
      json reply;
      try {
        reply = json::parse(sub->request(r.dump(), options.requestTimeoutMs), nullptr, false);
      } catch (const std::runtime_error&) {
        return Sent::Lost;
      }
      lastContact = Clock::now();
      if (r.value("type", "") == "frame_stats") {
        // Whatever the answer: an older server's error says it has none to give.
        LinkEvent e;
        e.kind = LinkEvent::Kind::FrameStats;
        e.generation = generation;
        e.epoch = reply.value("epoch", std::uint64_t(0));
        e.reply = std::move(reply);
        e.ticket = ticket;
        post(std::move(e));
      } else if (reply.value("type", "") == "ok" && reply.contains("epoch") && reply["epoch"].is_number_unsigned()) {
        const std::uint64_t epoch = reply["epoch"].get<std::uint64_t>();
        // A frame announced well below what this server already streamed: it was restarted
        // (the margin allows for another viewer's frame overtaking our reply).
        if (epoch + 2 < newestEpoch.load()) return Sent::Restarted;
        newestEpoch.store(std::max(newestEpoch.load(), epoch));
        LinkEvent e;
        e.kind = LinkEvent::Kind::Reply;
        e.generation = generation;
        e.epoch = epoch;
        e.eventTime = o.eventTime;
        e.ticket = ticket;
        post(std::move(e));
      } else {
        LinkEvent e;
        e.kind = LinkEvent::Kind::Error;
        e.generation = generation;
        e.text = "the server refused " + r.value("type", "a request") + ": " + reply.value("message", reply.dump());
        e.ticket = ticket;
        post(std::move(e));
      }
    }
    return Sent::Ok;
  }

  void ping() {
    json w;
    try {
      w = json::parse(sub->request(json({{"type", "hello"}, {"client", options.clientName}}).dump(), options.pingMs),
                      nullptr, false);
    } catch (const std::runtime_error&) {
      disconnect("lost the server at " + options.endpoint);
      return;
    }
    lastContact = Clock::now();
    // The welcome names the server's current frame, never older than any it streamed, unless
    // it is a new server: our picture of it is stale.
    if (w.is_object() && w.value("epoch", std::uint64_t(0)) < newestEpoch.load())
      disconnect("the server at " + options.endpoint + " restarted");
  }

  void run() {
    std::unique_lock lock(mutex);
    while (!stopping) {
      if (!sub) {
        lock.unlock();
        const bool ok = connect();
        lock.lock();
        if (!ok) {
          wakeLink.wait_for(lock, ms(options.retryMs), [&] { return stopping; });
          if (options.wake) options.wake();  // the status line changed
        }
        continue;
      }
      if (outbox.empty()) {
        wakeLink.wait_for(lock, ms(options.pingMs), [&] { return stopping || !outbox.empty(); });
        if (stopping) break;
        if (outbox.empty() && Clock::now() - lastContact >= ms(options.pingMs)) {
          lock.unlock();
          ping();
          lock.lock();
        }
        continue;
      }
      Outgoing o = std::move(outbox.front());
      outbox.pop_front();
      inFlight = true;
      lock.unlock();
      const Sent sent = deliver(o);
      if (sent == Sent::Lost) disconnect("lost the server at " + options.endpoint);
      if (sent == Sent::Restarted) disconnect("the server at " + options.endpoint + " restarted");
      lock.lock();
      inFlight = false;
      if (sent != Sent::Ok) outbox.push_front(std::move(o));  // sent again once reconnected
    }
    lock.unlock();
    sub.reset();
  }
};

ServerLink::ServerLink(LinkOptions options) : m_impl(std::make_unique<Impl>(std::move(options))) {}
ServerLink::~ServerLink() = default;

std::uint64_t ServerLink::sendCamera(std::vector<json> requests, Clock::time_point eventTime) {
  return m_impl->queue({std::move(requests), eventTime, "camera"});
}

std::uint64_t ServerLink::send(json request, Clock::time_point eventTime) {
  std::string type = request.value("type", "");
  const bool merges = type == "set_params" || type == "set_transfer_function";
  return m_impl->queue({{std::move(request)}, eventTime, merges ? type : ""});
}

std::vector<LinkEvent> ServerLink::poll() {
  std::vector<LinkEvent> out;
  std::lock_guard lock(m_impl->mutex);
  out.swap(m_impl->inbox);
  return out;
}

std::string ServerLink::status() const {
  std::lock_guard lock(m_impl->mutex);
  return m_impl->status;
}

bool ServerLink::connected() const {
  std::lock_guard lock(m_impl->mutex);
  return m_impl->isConnected;
}

bool ServerLink::busy() const {
  std::lock_guard lock(m_impl->mutex);
  return m_impl->inFlight || !m_impl->outbox.empty();
}

}  // namespace tilecast::viewer
