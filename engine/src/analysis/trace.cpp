#include "tilecast/trace.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <fstream>
#include <limits>
#include <optional>
#include <set>
#include <stdexcept>
#include <string>
#include <type_traits>

#include <nlohmann/json.hpp>

namespace tilecast {

namespace {

using nlohmann::json;

constexpr double kUsPerMs = 1000.0;
constexpr const char* kCategory = "tile-level";

std::string quoted(const std::filesystem::path& file) { return "'" + file.string() + "'"; }

// "L2 (3,4)". Appended piecewise: `"L" + std::to_string(...)` trips g++ 12's -Wrestrict at -O3.
std::string eventName(const TaskRecord& r) {
  std::string name = "L";
  name += std::to_string(r.level);
  name += " (";
  name += std::to_string(r.tileX);
  name += ',';
  name += std::to_string(r.tileY);
  name += ')';
  return name;
}

json completeEvent(const TaskRecord& r) {
  json event = {{"name", eventName(r)},
                {"cat", kCategory},
                {"ph", "X"},
                {"ts", r.startMs * kUsPerMs},
                {"dur", (r.endMs - r.startMs) * kUsPerMs},
                {"pid", 1},
                {"tid", r.thread},
                {"args",
                 {{"tile_x", r.tileX},
                  {"tile_y", r.tileY},
                  {"level", r.level},
                  {"samples", r.samples},
                  {"pixels", r.pixels},
                  {"sequence", r.sequence}}}};
  if (r.fill) event["args"]["fill"] = true;
  return event;
}

json metadataEvent(const char* what, int tid, const std::string& name) {
  return {{"name", what}, {"ph", "M"}, {"pid", 1}, {"tid", tid}, {"args", {{"name", name}}}};
}

// Field readers that say which event and field broke, so a hand-edited trace is easy to fix.
class EventReader {
 public:
  EventReader(const std::filesystem::path& file, std::size_t index, const json& event)
      : m_file(file), m_index(index), m_event(event) {}

  [[noreturn]] void fail(const std::string& field, const std::string& problem) const {
    throw std::runtime_error("trace file " + quoted(m_file) + ": event " + std::to_string(m_index) + ": '" + field +
                             "' " + problem);
  }
  const json& field(const json& object, const std::string& key, const std::string& path) const {
    auto it = object.find(key);
    if (it == object.end()) fail(path, "is missing");
    return *it;
  }
  double number(const json& object, const std::string& key, const std::string& path) const {
    const json& v = field(object, key, path);
    if (!v.is_number()) fail(path, "is not a number");
    double d = v.get<double>();
    if (!std::isfinite(d)) fail(path, "is not finite");
    return d;
  }
  int nonNegativeInt(const json& object, const std::string& key, const std::string& path) const {
    const json& v = field(object, key, path);
    if (!v.is_number_integer()) fail(path, "is not an integer");
    if (v.is_number_unsigned() ? v.get<std::uint64_t>() > std::uint64_t(std::numeric_limits<int>::max())
                               : v.get<std::int64_t>() < 0)
      fail(path, "is out of range (expected 0.." + std::to_string(std::numeric_limits<int>::max()) + ")");
    return static_cast<int>(v.get<std::int64_t>());
  }
  std::uint64_t unsignedInt(const json& object, const std::string& key, const std::string& path) const {
    const json& v = field(object, key, path);
    if (!v.is_number_unsigned()) fail(path, "is not a non-negative integer");
    return v.get<std::uint64_t>();
  }

  // Nothing when the event is not a tile-level (other tools' events, metadata).
  std::optional<TaskRecord> record() const {
    if (!m_event.is_object()) fail("", "is not a JSON object");
    const json& ph = field(m_event, "ph", "ph");
    if (!ph.is_string()) fail("ph", "is not a string");
    auto cat = m_event.find("cat");
    if (ph.get<std::string>() != "X" || cat == m_event.end() || *cat != kCategory) return std::nullopt;
    TaskRecord r;
    double tsUs = number(m_event, "ts", "ts");
    double durUs = number(m_event, "dur", "dur");
    if (durUs < 0) fail("dur", "is negative");
    r.startMs = tsUs / kUsPerMs;
    r.endMs = (tsUs + durUs) / kUsPerMs;
    r.thread = nonNegativeInt(m_event, "tid", "tid");
    const json& args = field(m_event, "args", "args");
    if (!args.is_object()) fail("args", "is not an object");
    r.tileX = nonNegativeInt(args, "tile_x", "args.tile_x");
    r.tileY = nonNegativeInt(args, "tile_y", "args.tile_y");
    r.level = nonNegativeInt(args, "level", "args.level");
    r.samples = unsignedInt(args, "samples", "args.samples");
    r.pixels = nonNegativeInt(args, "pixels", "args.pixels");
    r.sequence = unsignedInt(args, "sequence", "args.sequence");
    if (auto fill = args.find("fill"); fill != args.end()) {
      if (!fill->is_boolean()) fail("args.fill", "is not a boolean");
      r.fill = fill->get<bool>();
    }
    return r;
  }

 private:
  const std::filesystem::path& m_file;
  std::size_t m_index;
  const json& m_event;
};

// otherData is informative: a missing or odd entry leaves the default rather than failing the read.
template <class T> void readOptional(const json& other, const char* key, T& out) {
  auto it = other.find(key);
  if (it == other.end()) return;
  if constexpr (std::is_same_v<T, bool>) {
    if (it->is_boolean()) out = it->get<bool>();
  } else if constexpr (std::is_floating_point_v<T>) {
    if (it->is_number()) out = it->get<T>();
  } else {
    if (it->is_number_integer() && (std::is_signed_v<T> || it->is_number_unsigned())) out = it->get<T>();
  }
}

}  // namespace

void writeChromeTrace(const FrameStats& stats, const std::filesystem::path& file, const std::string& frameName) {
  json events = json::array();
  events.push_back(metadataEvent("process_name", 0, frameName));
  std::set<int> threads;
  for (const TaskRecord& r : stats.trace) threads.insert(r.thread);
  for (int t : threads) events.push_back(metadataEvent("thread_name", t, "worker " + std::to_string(t)));
  for (const TaskRecord& r : stats.trace) events.push_back(completeEvent(r));
  json doc = {{"traceEvents", std::move(events)},
              {"displayTimeUnit", "ms"},
              {"otherData",
               {{"frame", frameName},
                {"epoch", stats.epoch},
                {"totalMs", stats.totalMs},
                {"level0Ms", stats.level0Ms},
                {"threads", stats.threads},
                {"samples", stats.samples},
                {"rays", stats.rays},
                {"pixels", stats.pixels},
                {"tileLevels", stats.tileLevels},
                {"emptyTiles", stats.emptyTiles},
                {"cancelled", stats.cancelled}}}};

  std::ofstream out(file, std::ios::binary | std::ios::trunc);
  if (!out) throw std::runtime_error("cannot create trace file " + quoted(file));
  out << doc.dump() << '\n';
  out.close();
  if (!out) throw std::runtime_error("cannot write trace file " + quoted(file));
}

FrameStats readChromeTraceFrame(const std::filesystem::path& file) {
  std::ifstream in(file, std::ios::binary);
  if (!in) throw std::runtime_error("cannot open trace file " + quoted(file));
  json doc;
  try {
    doc = json::parse(in);
  } catch (const json::parse_error& e) {
    throw std::runtime_error("trace file " + quoted(file) + " is not valid JSON: " + e.what());
  }
  // Chrome also accepts a bare array of events; take it too.
  const json* events = &doc;
  if (doc.is_object()) {
    auto it = doc.find("traceEvents");
    if (it == doc.end()) throw std::runtime_error("trace file " + quoted(file) + ": 'traceEvents' is missing");
    events = &*it;
  }
  if (!events->is_array())
    throw std::runtime_error("trace file " + quoted(file) + ": 'traceEvents' is not an array");

  FrameStats stats;
  for (std::size_t i = 0; i < events->size(); ++i) {
    if (auto r = EventReader(file, i, (*events)[i]).record()) stats.trace.push_back(*r);
  }
  if (stats.trace.empty())
    throw std::runtime_error("trace file " + quoted(file) + " holds no tile-level events (\"cat\": \"tile-level\")");

  stats.tileLevels = static_cast<int>(stats.trace.size());
  for (const TaskRecord& r : stats.trace) {
    stats.pixels += r.pixels;
    stats.emptyTiles += r.fill;
    stats.totalMs = std::max(stats.totalMs, r.endMs);
  }
  if (doc.is_object()) {
    auto it = doc.find("otherData");
    if (it != doc.end() && it->is_object()) {
      readOptional(*it, "epoch", stats.epoch);
      readOptional(*it, "totalMs", stats.totalMs);
      readOptional(*it, "level0Ms", stats.level0Ms);
      readOptional(*it, "threads", stats.threads);
      readOptional(*it, "samples", stats.samples);
      readOptional(*it, "rays", stats.rays);
      readOptional(*it, "cancelled", stats.cancelled);
    }
  }
  return stats;
}

std::vector<TaskRecord> readChromeTrace(const std::filesystem::path& file) {
  return readChromeTraceFrame(file).trace;
}

}  // namespace tilecast
