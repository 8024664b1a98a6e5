#pragma once
// The SPH hydrodynamics operator: a layer of particles between a rigid wall (mirror
// particles) at x = 0 and a free boundary at ambient pressure, advanced by a second-order
// time integrator. Written once for any dimension and kernel (template parameters, chosen by
// the registry from the scene); the SPH formulation and its choices are in
// docs/sph-formulation.md.
#include <memory>
#include <stdexcept>
#include <string>

#include "framework/module.hpp"
#include "framework/scene.hpp"
#include "physics/sph_equations.hpp"

namespace bubbly {

struct SphSettings {
  int dimension = 1;
  double length = 0.05;   ///< layer thickness, m
  double spacing = 5e-5;  ///< initial particle spacing, m
  double h_factor = 1.3;  ///< h / spacing
  std::string kernel = "cubic_spline";
  std::string density = "continuity";                   ///< or "summation"
  std::string time_integrator = "predictor_corrector";  ///< or "verlet"
  std::string kernel_correction = "lattice";            ///< or "none"
  std::string left_boundary = "wall";                   ///< or "free"
  std::string surface_pressure = "outer";               ///< or "gauge"
  double cfl = 0.3;
  double alpha = 1.0, beta = 2.0;  ///< Monaghan artificial viscosity
  double p_initial = 1.519875e7;   ///< Pa
  double p_ambient = 101325.0;     ///< Pa, at the free boundary
  int threads = 1;

  static SphSettings from_scene(const Scene& scene);
};

/// The constants of the pair terms (physics/sph_equations.hpp's SphPairRule without its
/// kernel type), for a backend that evaluates them itself.
struct SphLayerConstants {
  double h, inv_h, grad_const, r2max;
  MonaghanViscosity av;
  double radius;  ///< the kernel's support, m
};

/// The operator's state between steps beyond the fields, for a backend that takes the steps
/// itself (framework/resident_layer.hpp) and hands them back.
struct SphRunState {
  double c_max, mu_max;  ///< the step bound's fastest signal speed and largest viscous mu
  double wall_impulse, ambient_impulse, ambient_work;
  bool have_rates;  ///< the last midpoint rates (acceleration(), density_rate()) exist
};

/// What the SPH operator exposes beyond the Operator interface (tests, probes, benchmarks).
class SphOperator : public Operator {
 public:
  virtual std::size_t particle_count() const = 0;
  virtual double smoothing_length() const = 0;
  /// Total impulse per unit area the wall has applied since t0 (N s / m^2 in 1D).
  virtual double wall_impulse() const = 0;
  /// Total impulse per unit area the ambient pressure has applied on the outer free boundary
  /// since t0 (zero with gauge pressure, where the wall's impulse is net of it).
  virtual double ambient_impulse() const = 0;
  /// The lattice first moment M1 of the kernel gradient (model.md §7), before correction.
  virtual double lattice_gradient_moment() const = 0;
  /// Recomputes summation density into `out` (the neighbour-count view of the particles,
  /// also when the dynamics uses the continuity equation).
  virtual void summation_density(double* out) const = 0;
  /// The SPH interpolant f~_i = sum_j (m_j / rho_j) f_j W_ij (seed eq. 5; self and mirror
  /// images included, normalised by the lattice moment M0 like summation density).
  virtual void interpolate(const double* f, double* out) const = 0;
  /// Neighbours within the kernel's support (mirror images included) at the last momentum
  /// sweep: zero means the particle has none, the seed's no-neighbour limit.
  virtual const int* neighbour_counts() const = 0;
  /// d rho / dt of the last momentum sweep (the midpoint rate), kg/m^3/s.
  virtual const double* density_rate() const = 0;
  // For a backend that takes the steps itself (framework/resident_layer.hpp); an operator
  // that cannot hand over its state (a scripted one in a test) throws std::logic_error.
  /// dv/dt of the last momentum sweep (component-major), m/s^2.
  virtual const double* acceleration() const { throw no_handover(); }
  virtual SphLayerConstants layer_constants() const { throw no_handover(); }
  virtual SphRunState run_state() const { throw no_handover(); }
  /// Takes over a state another backend reached (the fields are in the store): the step
  /// bound, the accumulators; the rates are then taken as missing.
  virtual void set_run_state(const SphRunState&) { throw no_handover(); }
  /// Takes over the last sweep's rates and neighbour counts as well (n each, 1D), so that
  /// the operator's checkpoint is the other backend's state: set_run_state with the rates.
  virtual void take_rates(const SphRunState&, const double* /*acc*/, const double* /*drho*/,
                          const int* /*neighbours*/) {
    throw no_handover();
  }

 private:
  static std::logic_error no_handover() {
    return std::logic_error("this SPH operator cannot hand its state to another backend");
  }
};

/// Builds the operator for the settings' dimension and kernel; `closure` must outlive it.
std::unique_ptr<SphOperator> make_sph_operator(const SphSettings& settings, Closure& closure);

}  // namespace bubbly
