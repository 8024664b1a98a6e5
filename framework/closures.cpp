#include "framework/closures.hpp"

#include <stdexcept>

#include "framework/gas_phase.hpp"

namespace bubbly {

std::vector<FieldUse> TaitClosure::fields() const {
  return {{{"rho", "kg/m^3", 1, true, "mixture density"}, Access::read},
          {{"p", "Pa", 1, true, "pressure of the medium (absolute)"}, Access::write},
          {{"c", "m/s", 1, false, "signal speed (frozen sound speed)"}, Access::write}};
}

void TaitClosure::bind(ParticleStore& store) {
  rho_ = store.data("rho");
  p_ = store.data("p");
  c_ = store.data("c");
}

namespace {

/// p and c for every particle, with the Tait exponent a compile-time constant when it is a
/// small integer (the loop then vectorises).
template <int N>
void tait_sweep(const Tait& t, const double* rho, double* p, double* c, std::size_t n) {
#pragma omp simd
  for (std::size_t i = 0; i < n; ++i) {
    const TaitState s = tait_state_fixed<N>(t, rho[i]);
    p[i] = s.p;
    c[i] = s.c;
  }
}

}  // namespace

void TaitClosure::evaluate(std::size_t n) {
  switch (tait_.n_integer) {
    case 7:
      tait_sweep<7>(tait_, rho_, p_, c_, n);
      break;
    case 6:
      tait_sweep<6>(tait_, rho_, p_, c_, n);
      break;
    case 5:
      tait_sweep<5>(tait_, rho_, p_, c_, n);
      break;
    default:
      tait_sweep<0>(tait_, rho_, p_, c_, n);
  }
}

void CutoffClosure::evaluate(std::size_t n) {
  const Tait t = tait_;
  for (std::size_t i = 0; i < n; ++i) {
    const double r = rho_[i];
    p_[i] = r >= t.rho0 ? tait_pressure(t, r) : p_void_;
    // In tension the liquid still carries sound at (about) c0: the CFL bound must not relax.
    c_[i] = tait_sound_speed(t, r >= t.rho0 ? r : t.rho0);
  }
}

double CutoffClosure::specific_energy(std::size_t i, double p_out) const {
  const double r = rho_[i];
  if (r >= tait_.rho0) return tait_specific_energy(tait_, r, p_out);
  return (p_void_ - p_out) * (1.0 / tait_.rho0 - 1.0 / r);
}

Tait tait_from_scene(const Scene& scene) {
  TaitParams q;
  q.p_ref = scene.real("eos.p_ref");
  q.rho0 = scene.real("eos.rho0");
  q.c0 = scene.real("eos.c0");
  q.n = scene.real("eos.n");
  return Tait::from(q);
}

std::unique_ptr<Closure> make_liquid_closure(const Scene& scene) {
  const Tait tait = tait_from_scene(scene);
  const std::string closure = scene.string("eos.closure");
  if (closure == "tait") return std::make_unique<TaitClosure>(tait);
  if (closure == "cutoff")
    return std::make_unique<CutoffClosure>(tait, void_pressure_from_scene(scene));
  if (closure == "two_phase")
    return std::make_unique<TwoPhaseClosure>(tait, void_pressure_from_scene(scene));
  scene.fail("eos.closure", "closure '" + closure + "' is not available in this build yet");
}

}  // namespace bubbly
