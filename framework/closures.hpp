#pragma once
// Closures of the single-phase liquid (model.md §2): the Tait law with tension allowed
// ("tait"), and the seed's cut-off law ("cutoff": p = p_void where rho < rho0). Both read the
// mixture density and write the pressure and the signal speed used by the CFL condition.
#include <memory>
#include <string>

#include "framework/module.hpp"
#include "framework/scene.hpp"
#include "physics/tait.hpp"

namespace bubbly {

class TaitClosure : public Closure {
 public:
  explicit TaitClosure(const Tait& tait) : tait_(tait) {}
  std::string name() const override { return "eos.tait"; }
  std::vector<FieldUse> fields() const override;
  void bind(ParticleStore& store) override;
  void evaluate(std::size_t n) override;
  double equilibrium_density(double p) const override { return tait_density(tait_, p); }
  double specific_energy(std::size_t i, double p_out) const override {
    return tait_specific_energy(tait_, rho_[i], p_out);
  }

 protected:
  Tait tait_;
  const double* rho_ = nullptr;
  double* p_ = nullptr;
  double* c_ = nullptr;
};

class CutoffClosure final : public TaitClosure {
 public:
  CutoffClosure(const Tait& tait, double p_void) : TaitClosure(tait), p_void_(p_void) {}
  std::string name() const override { return "eos.cutoff"; }
  void evaluate(std::size_t n) override;
  double specific_energy(std::size_t i, double p_out) const override;

 private:
  double p_void_;
};

/// Reads [eos] and builds the closure the scene names.
std::unique_ptr<Closure> make_liquid_closure(const Scene& scene);
/// The Tait parameters of [eos].
Tait tait_from_scene(const Scene& scene);

}  // namespace bubbly
