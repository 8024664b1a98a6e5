#include "framework/fields.hpp"

#include <fmt/format.h>

#include <stdexcept>

#include "framework/errors.hpp"

namespace bubbly {

ParticleStore::Field* ParticleStore::lookup(const std::string& name) {
  for (auto& f : fields_)
    if (f.spec.name == name) return &f;
  return nullptr;
}

const ParticleStore::Field* ParticleStore::lookup(const std::string& name) const {
  for (const auto& f : fields_)
    if (f.spec.name == name) return &f;
  return nullptr;
}

void ParticleStore::declare(const std::string& module, const std::vector<FieldUse>& uses) {
  for (const auto& u : uses) {
    Field* f = lookup(u.spec.name);
    if (!f) {
      fields_.push_back({u.spec, {}, {}, {}});
      f = &fields_.back();
    } else if (f->spec.unit != u.spec.unit || f->spec.components != u.spec.components) {
      throw SceneError("", "",
                       fmt::format("module '{}' declares field '{}' as [{}]x{}, another module "
                                   "as [{}]x{}",
                                   module, u.spec.name, u.spec.unit, u.spec.components,
                                   f->spec.unit, f->spec.components));
    }
    if (u.access == Access::write) {
      f->writers.push_back(module);
      if (f->spec.meaning.empty()) f->spec.meaning = u.spec.meaning;
      f->spec.output = f->spec.output || u.spec.output;
      f->spec.vector = f->spec.vector || u.spec.vector;  // the writer knows what it holds
    } else {
      f->readers.push_back(module);
    }
  }
}

void ParticleStore::allocate(std::size_t count, const std::string& scene_file) {
  for (const auto& f : fields_)
    if (f.writers.empty())
      throw SceneError(scene_file, "",
                       fmt::format("module '{}' reads field '{}', which no module of this scene "
                                   "provides",
                                   f.readers.front(), f.spec.name));
  count_ = count;
  for (auto& f : fields_) f.values.assign(count * static_cast<std::size_t>(f.spec.components), 0.0);
}

bool ParticleStore::has(const std::string& name) const { return lookup(name) != nullptr; }

double* ParticleStore::data(const std::string& name) {
  Field* f = lookup(name);
  if (!f) throw std::logic_error("field '" + name + "' is not declared by any active module");
  return f->values.data();
}

const double* ParticleStore::data(const std::string& name) const {
  const Field* f = lookup(name);
  if (!f) throw std::logic_error("field '" + name + "' is not declared by any active module");
  return f->values.data();
}

const FieldSpec& ParticleStore::spec(const std::string& name) const {
  const Field* f = lookup(name);
  if (!f) throw std::logic_error("field '" + name + "' is not declared by any active module");
  return f->spec;
}

std::vector<const FieldSpec*> ParticleStore::fields() const {
  std::vector<const FieldSpec*> out;
  for (const auto& f : fields_) out.push_back(&f.spec);
  return out;
}

}  // namespace bubbly
