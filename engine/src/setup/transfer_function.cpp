#include "tilecast/transfer_function.hpp"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <sstream>

#include <nlohmann/json.hpp>

#include "tilecast/parameters.hpp"


namespace tilecast {

namespace {

template <class P> void checkSorted(const std::vector<P>& points, const char* what) {
  if (points.empty()) throw TransferFunctionError(std::string(what) + ": needs at least one point");
  for (std::size_t i = 0; i < points.size(); ++i) {
    if (!std::isfinite(points[i].value))
      throw TransferFunctionError(std::string(what) + ": point " + std::to_string(i) + " has a non-finite value");
    if (i > 0 && points[i].value < points[i - 1].value)
      throw TransferFunctionError(std::string(what) + ": values must not decrease (point " + std::to_string(i) + ")");
  }
}

// Index of the segment [i, i+1] holding v, and the fraction along it, for sorted points.
template <class P> std::pair<std::size_t, double> locate(const std::vector<P>& points, double v) {
  auto it = std::upper_bound(points.begin(), points.end(), v,
                             [](double x, const P& p) { return x < p.value; });
  std::size_t hi = std::size_t(it - points.begin());
  if (hi == 0) return {0, 0.0};
  if (hi == points.size()) return {points.size() - 1, 0.0};
  std::size_t lo = hi - 1;
  double span = points[hi].value - points[lo].value;
  return {lo, span > 0 ? (v - points[lo].value) / span : 0.0};
}

}  // namespace

TransferFunction::TransferFunction(std::vector<ColourPoint> colour, std::vector<OpacityPoint> opacity,
                                   double unitLengthMm)
    : m_colour(std::move(colour)), m_opacity(std::move(opacity)), m_unitLengthMm(unitLengthMm) {
  checkSorted(m_colour, "colour");
  checkSorted(m_opacity, "opacity");
  if (!(unitLengthMm > 0) || !std::isfinite(unitLengthMm))
    throw TransferFunctionError("unitLengthMm: must be positive");
  for (const auto& p : m_colour)
    for (int c = 0; c < 3; ++c)
      if (!(p.rgb[c] >= 0 && p.rgb[c] <= 1)) throw TransferFunctionError("colour: components must be in [0, 1]");
  for (const auto& p : m_opacity)
    if (!(p.alpha >= 0 && p.alpha <= 1)) throw TransferFunctionError("opacity: alpha must be in [0, 1]");
}

Vec3 TransferFunction::colour(double value) const {
  auto [i, f] = locate(m_colour, value);
  if (f == 0.0) return m_colour[i].rgb;
  return m_colour[i].rgb + (m_colour[i + 1].rgb - m_colour[i].rgb) * f;
}

double TransferFunction::alpha(double value) const {
  auto [i, f] = locate(m_opacity, value);
  if (f == 0.0) return m_opacity[i].alpha;
  return m_opacity[i].alpha + (m_opacity[i + 1].alpha - m_opacity[i].alpha) * f;
}

double TransferFunction::sigmaPerMm(double value) const {
  double a = alpha(value);
  if (a >= 1.0) return INFINITY;
  return -std::log1p(-a) / m_unitLengthMm;
}

ValueRange TransferFunction::domain() const {
  return {std::min(m_colour.front().value, m_opacity.front().value),
          std::max(m_colour.back().value, m_opacity.back().value)};
}

TransferFunction TransferFunction::shifted(double offset) const {
  TransferFunction r = *this;
  for (auto& p : r.m_colour) p.value += offset;
  for (auto& p : r.m_opacity) p.value += offset;
  return r;
}

namespace {

struct Preset {
  const char* name;
  bool relative;  // values are fractions of the volume's range
  std::vector<ColourPoint> colour;
  std::vector<OpacityPoint> opacity;
};

const std::vector<Preset>& presets() {
  static const std::vector<Preset> kPresets = {
      {"ct-bone", false,
       {{-1000, {0, 0, 0}}, {150, {0.55, 0.25, 0.15}}, {300, {0.88, 0.6, 0.32}},
        {700, {1, 0.94, 0.84}}, {1500, {1, 1, 1}}},
       {{-1000, 0}, {160, 0}, {300, 0.2}, {700, 0.7}, {1500, 0.95}}},
      {"ct-skin", false,
       {{-1000, {0, 0, 0}}, {-500, {0.75, 0.5, 0.4}}, {0, {0.95, 0.78, 0.66}}, {500, {1, 0.95, 0.88}},
        {1500, {1, 1, 1}}},
       {{-1000, 0}, {-550, 0}, {-350, 0.6}, {200, 0.6}, {500, 0.9}}},
      {"ct-soft-tissue", false,
       {{-1000, {0, 0, 0}}, {-100, {0.6, 0.3, 0.2}}, {40, {0.85, 0.45, 0.35}}, {300, {1, 0.85, 0.7}},
        {1500, {1, 1, 1}}},
       {{-1000, 0}, {-150, 0}, {-50, 0.01}, {80, 0.04}, {300, 0.15}, {1000, 0.6}}},
      {"ct-glass", false,
       {{-1000, {0, 0, 0}}, {-400, {0.3, 0.45, 0.7}}, {100, {0.8, 0.8, 0.85}}, {1000, {1, 1, 1}}},
       {{-1000, 0}, {-500, 0}, {0, 0.002}, {400, 0.004}, {1500, 0.02}}},
      {"mri", true,
       {{0, {0, 0, 0}}, {0.15, {0.45, 0.35, 0.3}}, {0.4, {0.85, 0.75, 0.65}}, {1, {1, 1, 1}}},
       {{0, 0}, {0.12, 0}, {0.3, 0.04}, {0.6, 0.25}, {1, 0.5}}},
      {"grayscale", true, {{0, {0, 0, 0}}, {1, {1, 1, 1}}}, {{0, 0}, {1, 0.2}}},
  };
  return kPresets;
}

template <class P> void toAbsolute(std::vector<P>& points, ValueRange range) {
  double span = range.hi > range.lo ? range.hi - range.lo : 1.0;
  for (auto& p : points) p.value = range.lo + p.value * span;
}

}  // namespace

std::vector<std::string> presetNames() {
  std::vector<std::string> names;
  for (const auto& p : presets()) names.emplace_back(p.name);
  return names;
}

TransferFunction presetTransferFunction(std::string_view name, ValueRange range, double huOffset) {
  for (const auto& p : presets()) {
    if (name != p.name) continue;
    auto colour = p.colour;
    auto opacity = p.opacity;
    if (p.relative) {
      toAbsolute(colour, range);
      toAbsolute(opacity, range);
    }
    TransferFunction tf(std::move(colour), std::move(opacity));
    if (!p.relative) tf = tf.shifted(huOffset);
    tf.name = p.name;
    return tf;
  }
  std::string known;
  for (const auto& n : presetNames()) known += (known.empty() ? "" : ", ") + n;
  throw TransferFunctionError("unknown transfer function preset '" + std::string(name) + "' (known: " + known + ")");
}

TransferFunction defaultTransferFunction(const Volume& volume) {
  const bool ctLike = (volume.type() == VoxelType::I16 || volume.type() == VoxelType::U16) &&
                      volume.range().hi - volume.range().lo > 1500;
  return presetTransferFunction(ctLike ? "ct-bone" : "grayscale", volume.range(), guessHuOffset(volume));
}

double guessHuOffset(const Volume& volume) { return volume.range().lo < -500 ? 0.0 : 1000.0; }

namespace {

// A point as a short text for messages; dump() itself would throw on invalid UTF-8.
std::string shortDump(const nlohmann::json& j) {
  std::string s = j.dump(-1, ' ', false, nlohmann::json::error_handler_t::replace);
  return s.size() > 60 ? s.substr(0, 57) + "..." : s;
}

}  // namespace

TransferFunction parseTransferFunction(std::string_view text, ValueRange range, const std::string& source) {
  using nlohmann::json;
  auto fail = [&](const std::string& field, const std::string& msg) -> TransferFunctionError {
    return TransferFunctionError(source + ": field '" + field + "': " + msg);
  };
  // Nesting is bounded before parsing: printing or destroying a deep value recurses per level.
  try {
    checkJsonNesting(text);
  } catch (const ParameterError& e) {
    throw TransferFunctionError(source + ": " + e.what());
  }
  json j;
  try {
    j = json::parse(text);
  } catch (const json::exception& e) {  // parse_error, and out_of_range for a number like 1e400
    throw TransferFunctionError(source + ": not valid JSON: " + e.what());
  }
  if (!j.is_object()) throw TransferFunctionError(source + ": expected a JSON object");
  // Every field is known: a misspelt one would otherwise be ignored without a word.
  for (auto it = j.begin(); it != j.end(); ++it)
    if (it.key() != "name" && it.key() != "unitLengthMm" && it.key() != "colour" && it.key() != "color" &&
        it.key() != "opacity" && it.key() != "relative")
      throw fail(it.key(), "unknown field (known: name, unitLengthMm, colour or color, opacity, relative)");
  if (j.contains("colour") && j.contains("color")) throw fail("color", "give 'colour' or 'color', not both");
  if (j.contains("relative") && !j["relative"].is_boolean()) throw fail("relative", "expected true or false");
  if (j.contains("name") && !j["name"].is_string()) throw fail("name", "expected a string");
  const bool relative = j.value("relative", false);
  double unit = 1.0;
  if (j.contains("unitLengthMm")) {
    if (!j["unitLengthMm"].is_number()) throw fail("unitLengthMm", "expected a number");
    unit = j["unitLengthMm"].get<double>();
  }
  const char* colourKey = j.contains("colour") ? "colour" : "color";
  if (!j.contains(colourKey) || !j[colourKey].is_array())
    throw fail("colour", "expected an array of [value, r, g, b]");
  if (!j.contains("opacity") || !j["opacity"].is_array())
    throw fail("opacity", "expected an array of [value, alpha]");
  std::vector<ColourPoint> colour;
  for (const auto& p : j[colourKey]) {
    if (!p.is_array() || p.size() != 4 || !std::all_of(p.begin(), p.end(), [](const json& x) { return x.is_number(); }))
      throw fail(colourKey, "expected [value, r, g, b] numbers, got " + shortDump(p));
    colour.push_back({p[0].get<double>(), {p[1].get<double>(), p[2].get<double>(), p[3].get<double>()}});
  }
  std::vector<OpacityPoint> opacity;
  for (const auto& p : j["opacity"]) {
    if (!p.is_array() || p.size() != 2 || !p[0].is_number() || !p[1].is_number())
      throw fail("opacity", "expected [value, alpha] numbers, got " + shortDump(p));
    opacity.push_back({p[0].get<double>(), p[1].get<double>()});
  }
  if (relative) {
    toAbsolute(colour, range);
    toAbsolute(opacity, range);
  }
  try {
    TransferFunction tf(std::move(colour), std::move(opacity), unit);
    tf.name = j.value("name", source);
    return tf;
  } catch (const TransferFunctionError& e) {
    throw TransferFunctionError(source + ": " + e.what());
  }
}

std::string transferFunctionJson(const TransferFunction& tf) {
  nlohmann::json colour = nlohmann::json::array(), opacity = nlohmann::json::array();
  for (const ColourPoint& p : tf.colourPoints()) colour.push_back({p.value, p.rgb.x, p.rgb.y, p.rgb.z});
  for (const OpacityPoint& p : tf.opacityPoints()) opacity.push_back({p.value, p.alpha});
  return nlohmann::json{{"name", tf.name}, {"unitLengthMm", tf.unitLengthMm()}, {"colour", colour}, {"opacity", opacity}}
      .dump();
}

TransferFunction loadTransferFunction(const std::filesystem::path& file, ValueRange range) {
  std::ifstream in(file, std::ios::binary);
  if (!in) throw TransferFunctionError(file.string() + ": cannot open the transfer function file");
  std::ostringstream text;
  text << in.rdbuf();
  return parseTransferFunction(text.str(), range, file.string());
}

}  // namespace tilecast
