#pragma once
// Particle storage as structure-of-arrays. A field exists only when an active module declares
// it; each module says which fields it reads and which it writes, and the store refuses a
// scene whose modules read a field that none of them writes.
#include <cstddef>
#include <string>
#include <vector>

namespace bubbly {

struct FieldSpec {
  std::string name;
  std::string unit;
  int components = 1;  ///< vector fields (x, v) have `dim` components
  bool output = true;  ///< written to snapshots
  std::string meaning;
  bool vector = false;  ///< a spatial vector: written N x dim even in 1D
};

enum class Access { read, write };

/// One module's use of one field.
struct FieldUse {
  FieldSpec spec;
  Access access;
};

class ParticleStore {
 public:
  /// Declares every field that `uses` names, from the modules of one scene; throws
  /// SceneError (exit 2) when a module reads a field that no module writes, or two modules
  /// disagree on a field's unit or size.
  void declare(const std::string& module, const std::vector<FieldUse>& uses);
  /// Checks the declarations and allocates every field with `count` particles, zeroed.
  void allocate(std::size_t count, const std::string& scene_file);

  std::size_t size() const { return count_; }
  bool has(const std::string& name) const;
  /// Component-major data: component k of particle i is at data(name)[k * size() + i].
  double* data(const std::string& name);
  const double* data(const std::string& name) const;
  const FieldSpec& spec(const std::string& name) const;
  /// Every field, in declaration order.
  std::vector<const FieldSpec*> fields() const;

 private:
  struct Field {
    FieldSpec spec;
    std::vector<std::string> writers, readers;
    std::vector<double> values;
  };
  Field* lookup(const std::string& name);
  const Field* lookup(const std::string& name) const;
  std::vector<Field> fields_;
  std::size_t count_ = 0;
};

}  // namespace bubbly
