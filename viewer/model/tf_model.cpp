#include "tf_model.hpp"

#include <algorithm>
#include <cmath>

namespace tilecast::viewer {

namespace {

// The bounds a point may move within: its neighbours' values, or the range at the ends.
template <class P> std::pair<double, double> between(const std::vector<P>& points, std::size_t i, ValueRange range) {
  const double lo = i > 0 ? points[i - 1].value : std::min(range.lo, points[i].value);
  const double hi = i + 1 < points.size() ? points[i + 1].value : std::max(range.hi, points[i].value);
  return {lo, hi};
}

template <class P> std::size_t insertSorted(std::vector<P>& points, P p) {
  auto it = std::upper_bound(points.begin(), points.end(), p.value, [](double v, const P& q) { return v < q.value; });
  const std::size_t index = std::size_t(it - points.begin());
  points.insert(it, p);
  return index;
}

}  // namespace

EditableTf EditableTf::from(const TransferFunction& tf) {
  return {tf.name, tf.unitLengthMm(), tf.colourPoints(), tf.opacityPoints()};
}

TransferFunction EditableTf::build() const {
  TransferFunction tf(colour, opacity, unitLengthMm);
  tf.name = name;
  return tf;
}

nlohmann::json EditableTf::toJson() const { return nlohmann::json::parse(transferFunctionJson(build())); }

EditableTf EditableTf::fromJson(const nlohmann::json& j, ValueRange range) {
  return from(parseTransferFunction(j.dump(), range, "tf"));
}

void moveOpacityPoint(EditableTf& tf, std::size_t i, double value, double alpha, ValueRange range) {
  if (i >= tf.opacity.size()) return;
  auto [lo, hi] = between(tf.opacity, i, range);
  tf.opacity[i] = {std::clamp(value, lo, hi), std::clamp(alpha, 0.0, 1.0)};
}

std::size_t addOpacityPoint(EditableTf& tf, double value, double alpha, ValueRange range) {
  return insertSorted(tf.opacity, OpacityPoint{std::clamp(value, range.lo, range.hi), std::clamp(alpha, 0.0, 1.0)});
}

bool removeOpacityPoint(EditableTf& tf, std::size_t i) {
  if (tf.opacity.size() <= 1 || i >= tf.opacity.size()) return false;
  tf.opacity.erase(tf.opacity.begin() + std::ptrdiff_t(i));
  return true;
}

void moveColourPoint(EditableTf& tf, std::size_t i, double value, ValueRange range) {
  if (i >= tf.colour.size()) return;
  auto [lo, hi] = between(tf.colour, i, range);
  tf.colour[i].value = std::clamp(value, lo, hi);
}

std::size_t addColourPoint(EditableTf& tf, double value, ValueRange range) {
  value = std::clamp(value, range.lo, range.hi);
  const Vec3 rgb = tf.colour.empty() ? Vec3{1, 1, 1} : tf.build().colour(value);
  return insertSorted(tf.colour, ColourPoint{value, rgb});
}

bool removeColourPoint(EditableTf& tf, std::size_t i) {
  if (tf.colour.size() <= 1 || i >= tf.colour.size()) return false;
  tf.colour.erase(tf.colour.begin() + std::ptrdiff_t(i));
  return true;
}

const std::vector<WindowLevel>& ctWindows() {
  // Level and width in HU as commonly used for reading CT (e.g. Radiopaedia's "windowing").
  static const std::vector<WindowLevel> kWindows = {
      {"brain", 40, 80}, {"soft tissue", 40, 400}, {"lung", -600, 1500}, {"bone", 400, 1800}};
  return kWindows;
}

EditableTf windowLevelTf(double level, double width, double maxAlpha) {
  width = std::max(width, 1e-6);
  const double lo = level - width / 2, hi = level + width / 2;
  EditableTf tf;
  tf.name = "window";
  tf.colour = {{lo, {0, 0, 0}}, {hi, {1, 1, 1}}};
  tf.opacity = {{lo, 0}, {hi, std::clamp(maxAlpha, 0.0, 1.0)}};
  return tf;
}

}  // namespace tilecast::viewer
