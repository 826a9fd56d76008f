#include "tilecast/scene.hpp"

#include <algorithm>
#include <stdexcept>

namespace tilecast {

const char* toString(FieldKind kind) {
  switch (kind) {
    case FieldKind::Scalar: return "scalar";
    case FieldKind::Dose: return "dose";
    case FieldKind::Labels: return "labels";
  }
  return "?";
}

FieldKind parseFieldKind(std::string_view name) {
  for (FieldKind k : {FieldKind::Scalar, FieldKind::Dose, FieldKind::Labels})
    if (name == toString(k)) return k;
  throw std::invalid_argument("unknown field kind '" + std::string(name) + "' (known: scalar, dose, labels)");
}

namespace {

void checkField(const Field& field) {
  if (field.name.empty()) throw std::invalid_argument("scene: a field needs a name");
  if (!field.volume) throw std::invalid_argument("scene: field '" + field.name + "' has no volume");
  if (field.volume->empty()) throw std::invalid_argument("scene: the volume of field '" + field.name + "' is empty");
}

}  // namespace

Scene Scene::single(std::shared_ptr<const Volume> volume, TransferFunction transferFunction, std::string name) {
  Scene scene;
  scene.add({std::move(name), FieldKind::Scalar, std::move(volume), std::move(transferFunction)});
  return scene;
}

Field& Scene::add(Field field) {
  checkField(field);
  if (find(field.name)) throw std::invalid_argument("scene: there is already a field named '" + field.name + "'");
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
