#include "tilecast/scene.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>
#include <vector>

namespace tilecast {

const char* toString(FieldKind kind) {
  switch (kind) {
    case FieldKind::Scalar: return "scalar";
    case FieldKind::Dose: return "dose";
    case FieldKind::Labels: return "labels";
    case FieldKind::Structure: return "structure";
  }
  return "?";
}

FieldKind parseFieldKind(std::string_view name) {
  for (FieldKind k : {FieldKind::Scalar, FieldKind::Dose, FieldKind::Labels, FieldKind::Structure})
    if (name == toString(k)) return k;
  throw std::invalid_argument("unknown field kind '" + std::string(name) + "' (known: scalar, dose, labels, structure)");
}

namespace {

void checkField(const Field& field) {
  if (field.name.empty()) throw std::invalid_argument("scene: a field needs a name");
  if (!field.volume) throw std::invalid_argument("scene: field '" + field.name + "' has no volume");
  if (field.volume->empty()) throw std::invalid_argument("scene: the volume of field '" + field.name + "' is empty");
}

}  // namespace

double isodoseDensity(double percent) { return std::pow(percent / 100, 4); }

Vec3 isodoseColour(double percent) {
  const double* at = kIsodoseLevelsPercent;
  constexpr int n = int(std::size(kIsodoseLevelsPercent));
  if (!(percent > at[0])) return kIsodoseColours[0];
  for (int i = 1; i < n; ++i)
    if (percent <= at[i]) {
      const double f = (percent - at[i - 1]) / (at[i] - at[i - 1]);
      return kIsodoseColours[i - 1] * (1 - f) + kIsodoseColours[i] * f;
    }
  return kIsodoseColours[n - 1];
}

namespace {

// The dose the percentages refer to: the prescription, or the dose's maximum without one.
double prescriptionFor(const DoseRendering& display, double maxDoseGy) {
  const double rx = display.prescriptionGy > 0 ? display.prescriptionGy : maxDoseGy;
  if (!(rx > 0) || !std::isfinite(rx))
    throw std::invalid_argument("dose: no prescription to draw the dose against (prescription 0 and the dose field's "
                                "maximum is " + std::to_string(maxDoseGy) + " Gy)");
  return rx;
}

}  // namespace

TransferFunction doseTransferFunction(const DoseRendering& display, double maxDoseGy) {
  const double rx = prescriptionFor(display, maxDoseGy);
  // Extinction per mm → opacity over unitLengthMm = 1 mm.
  auto alphaOf = [](double sigmaPerMm) { return -std::expm1(-sigmaPerMm); };
  const double sigma = display.opacityPerMm;
  std::vector<ColourPoint> colour;
  std::vector<OpacityPoint> opacity;
  if (display.style == DoseRendering::Style::Surfaces) {
    colour = {{0, {1, 1, 1}}};
    opacity = {{0, 0.0}};
  } else if (display.style == DoseRendering::Style::Colormap && !display.transferFunction.colourPoints().empty()) {
    // The user's function, its value axis from % of the prescription to Gy.
    const TransferFunction& user = display.transferFunction;
    for (const ColourPoint& p : user.colourPoints()) colour.push_back({p.value / 100 * rx, p.rgb});
    for (const OpacityPoint& p : user.opacityPoints()) opacity.push_back({p.value / 100 * rx, p.alpha});
    TransferFunction tf(std::move(colour), std::move(opacity), user.unitLengthMm());
    tf.name = user.name.empty() ? "dose-function" : "dose-" + user.name;
    return tf;
  } else if (display.style == DoseRendering::Style::Colormap) {
    const double floor = display.floorPercent / 100 * rx;
    const Vec3 wash[] = {{0, 0.2, 1}, {0, 0.85, 1}, {0.1, 0.9, 0.2}, {1, 0.9, 0}, {1, 0.1, 0.05}};
    const Vec3 hot[] = {{0.35, 0, 0}, {0.85, 0.1, 0}, {1, 0.5, 0}, {1, 0.9, 0.1}, {1, 1, 0.85}};
    const Vec3 red[] = {{1, 0.15, 0.1}, {1, 0.15, 0.1}, {1, 0.15, 0.1}, {1, 0.15, 0.1}, {1, 0.15, 0.1}};
    const Vec3* map = display.colourMap == "hot" ? hot : display.colourMap == "red" ? red : wash;
    const double at[] = {display.floorPercent / 100, 0.4, 0.7, 1.0, 1.1};
    for (int i = 0; i < 5; ++i) colour.push_back({std::max(at[i] * rx, i == 0 ? 0.0 : floor), map[i]});
    std::sort(colour.begin(), colour.end(), [](const ColourPoint& a, const ColourPoint& b) { return a.value < b.value; });
    opacity = {{floor, 0.0}, {rx, alphaOf(sigma)}};
  } else {
    const std::vector<double>& levels = display.levelsPercent;
    opacity.push_back({0, 0.0});
    colour.push_back({0, isodoseColour(levels.front())});
    for (std::size_t i = 0; i < levels.size(); ++i) {
      const double level = levels[i] / 100 * rx;
      // A step at the level: the band below keeps its look up to the level, the band above starts there.
      opacity.push_back({level, opacity.back().alpha});
      opacity.push_back({level, alphaOf(sigma * isodoseDensity(levels[i]))});
      if (i > 0) colour.push_back({level, isodoseColour(levels[i - 1])});
      colour.push_back({level, isodoseColour(levels[i])});
    }
  }
  TransferFunction tf(std::move(colour), std::move(opacity), 1.0);
  tf.name = std::string("dose-") + toString(display.style);
  if (display.style == DoseRendering::Style::Colormap) tf.name += "-" + display.colourMap;
  return tf;
}

TransferFunction classifyingFunction(const Field& field, const RenderSettings& settings) {
  if (field.kind == FieldKind::Structure) {  // a surface only: no medium
    TransferFunction none({{0, field.colour}}, {{0, 0.0}}, 1.0);
    none.name = "structure";
    return none;
  }
  if (field.kind != FieldKind::Dose) return field.transferFunction;
  return doseTransferFunction(settings.dose, field.volume->range().hi);
}

std::vector<SurfaceLevel> fieldSurfaces(const Field& field, const RenderSettings& settings) {
  const double alpha = settings.dose.surfaceOpacity;
  if (field.kind == FieldKind::Structure) {
    if (settings.dose.structureStyle == DoseRendering::StructureStyle::Outlines) return {{0.5, field.colour, 1.0, true}};
    return {{0.5, field.colour, alpha}};
  }
  if (field.kind != FieldKind::Dose || settings.dose.style != DoseRendering::Style::Surfaces) return {};
  const double rx = prescriptionFor(settings.dose, field.volume->range().hi);
  std::vector<SurfaceLevel> out;
  for (double pct : settings.dose.levelsPercent) out.push_back({pct / 100 * rx, isodoseColour(pct), alpha});
  return out;
}

Scene Scene::single(std::shared_ptr<const Volume> volume, TransferFunction transferFunction, std::string name) {
  Scene scene;
  scene.add({std::move(name), FieldKind::Scalar, std::move(volume), std::move(transferFunction)});
  return scene;
}

Field& Scene::add(Field field) {
  checkField(field);
  if (find(field.name)) throw std::invalid_argument("scene: there is already a field named '" + field.name + "'");
  if (size() >= kMaxSceneFields)
    throw std::invalid_argument("scene: at most " + std::to_string(kMaxSceneFields) + " fields, so not '" +
                                field.name + "'");
  return m_fields.emplace_back(std::move(field));
}

bool Scene::remove(std::string_view name) {
  auto it = std::find_if(m_fields.begin(), m_fields.end(), [&](const Field& f) { return f.name == name; });
  if (it == m_fields.end()) return false;
  m_fields.erase(it);
  return true;
}

const Field* Scene::find(std::string_view name) const {
  for (const Field& f : m_fields)
    if (f.name == name) return &f;
  return nullptr;
}

Field* Scene::find(std::string_view name) {
  return const_cast<Field*>(static_cast<const Scene&>(*this).find(name));
}

void Scene::validate() const {
  if (m_fields.empty()) throw std::invalid_argument("scene: no field to render");
  for (std::size_t i = 0; i < m_fields.size(); ++i) {
    checkField(m_fields[i]);
    for (std::size_t j = 0; j < i; ++j)
      if (m_fields[j].name == m_fields[i].name)
        throw std::invalid_argument("scene: two fields are named '" + m_fields[i].name + "'");
  }
}

}  // namespace tilecast
