#pragma once
// The bubble system of a particle with gas-phase laws (physics/gas_law.hpp): the rho-frozen IKW
// particle (physics/ikw_particle.hpp) with y = (R, R', the laws' states in the order of Laws),
// size = 2 + the sum of the laws' states. The laws change the bubble's equations through
//     p_g = p_g0 (R0 / R)^(3 gamma) X^gamma,   X = product of the laws' gas_content(y)
// (the polytropic law per unit gas mass, p_g ~ (m/V)^gamma; X = m/m0 when a law moves gas in or
// out; with gamma = 1 the ideal gas at constant temperature), and
//     p_B = p_g + p_v - 2 sigma/R - 4 mu R'/R + sum of the laws' wall_pressure,
// and integrate their own states with the laws' rhs. A law may also change the medium before
// the system is built (configure: e.g. an effective polytropic exponent and damping).
//
// BubbleSystem<> is the IKW particle itself: at_density() returns an IkwParticleSystem, so a
// scene without laws runs exactly the code it ran before there were laws.
//
// Every composed system keeps the interface of the single-system integrators (solvers/ode.hpp):
// size, at_density(rho), rhs, jacobian, admissible, host and device.
#include <cmath>
#include <cstddef>
#include <tuple>

#include "physics/gas_law.hpp"
#include "physics/host_device.hpp"
#include "physics/ikw_particle.hpp"

namespace bubbly {

namespace detail {

/// The laws of a system, held by value one after the other (no std::tuple: device code).
template <class... Laws>
struct LawPack {
  static constexpr int states = 0;
  BUBBLY_HD double gas_content(const double*) const { return 1.0; }
  BUBBLY_HD double wall_pressure(const WallState&, const double*) const { return 0.0; }
  BUBBLY_HD void rhs(const WallState&, const double*, double*) const {}
  BUBBLY_HD bool admissible(const double*) const { return true; }
  void initial_state(double*) const {}
  void scales(double*) const {}
  template <class AllParams>
  static void configure(const AllParams&, IkwParams&) {}
  template <class AllParams>
  static LawPack make(const AllParams&, const IkwParams&, const IkwParticleSystem&) {
    return {};
  }
};

template <class Law, class... Rest>
struct LawPack<Law, Rest...> {
  static constexpr int states = Law::states + LawPack<Rest...>::states;
  Law head;
  LawPack<Rest...> tail;

  BUBBLY_HD double gas_content(const double* y) const {
    return head.gas_content(y) * tail.gas_content(y + Law::states);
  }
  BUBBLY_HD double wall_pressure(const WallState& w, const double* y) const {
    return head.wall_pressure(w, y) + tail.wall_pressure(w, y + Law::states);
  }
  BUBBLY_HD void rhs(const WallState& w, const double* y, double* f) const {
    head.rhs(w, y, f);
    tail.rhs(w, y + Law::states, f + Law::states);
  }
  BUBBLY_HD bool admissible(const double* y) const {
    return head.admissible(y) && tail.admissible(y + Law::states);
  }
  void initial_state(double* y) const {
    head.initial_state(y);
    tail.initial_state(y + Law::states);
  }
  void scales(double* s) const {
    head.scales(s);
    tail.scales(s + Law::states);
  }
  template <class AllParams>
  static void configure(const AllParams& all, IkwParams& medium) {
    Law::configure(std::get<typename Law::Params>(all), medium);
    LawPack<Rest...>::configure(all, medium);
  }
  template <class AllParams>
  static LawPack make(const AllParams& all, const IkwParams& medium,
                      const IkwParticleSystem& core) {
    return {Law::make(std::get<typename Law::Params>(all), medium, core),
            LawPack<Rest...>::make(all, medium, core)};
  }
};

}  // namespace detail

template <class... Laws>
struct BubbleSystem {
  static constexpr int extra = detail::LawPack<Laws...>::states;
  static constexpr int size = 2 + extra;

  IkwParticleSystem core;  ///< the IKW particle, with the medium as the laws configured it
  detail::LawPack<Laws...> laws;
  double typical[size];  ///< magnitudes of the components, for the finite-difference Jacobian

  /// The system of a particle of mixture density rho in the medium `p`, the laws' parameters
  /// taken from `all` (a tuple holding every law's Params). Host only.
  template <class AllParams>
  static BubbleSystem make(const IkwParams& p, const AllParams& all, double rho) {
    IkwParams medium = p;
    detail::LawPack<Laws...>::configure(all, medium);
    BubbleSystem s{};
    s.core = IkwParticleSystem::make(medium, rho);
    s.laws = detail::LawPack<Laws...>::make(all, medium, s.core);
    s.typical[0] = medium.R0;
    s.typical[1] = 1.0;  // m/s
    s.laws.scales(s.typical + 2);
    return s;
  }

  /// The medium after the laws configured it (gamma, wall terms), for the closure.
  BUBBLY_HD BubbleSystem at_density(double rho_new) const {
    BubbleSystem s = *this;
    s.core = core.at_density(rho_new);
    return s;
  }

  /// The system of a bubble step from radius R, as IkwParticleSystem::about: here the same
  /// system, since the laws' gas pressure depends on their gas content too and is taken by the
  /// power (gas_pressure below).
  BUBBLY_HD BubbleSystem about(double) const { return *this; }
  BUBBLY_HD BubbleSystem about(double, double) const { return *this; }

  /// The state at t = 0: R0 at rest (or R'0), the laws' initial states.
  void initial_state(double R0, double Rdot0, double* y) const {
    y[0] = R0;
    y[1] = Rdot0;
    laws.initial_state(y + 2);
  }

  /// The typical magnitude of every component (tolerances: atol_k = rtol * scale_k).
  void scales(double* s) const {
    for (int k = 0; k < size; ++k) s[k] = typical[k];
  }

  /// Gas pressure at state y, Pa.
  BUBBLY_HD double gas_pressure(const double* y) const {
    const double X = laws.gas_content(y + 2);
    // (R0/R)^(3 gamma) X^gamma = exp(-3 gamma (log R - log(X)/3)).
    return core.gas_coef * std::exp(core.gas_exponent * (std::log(y[0]) - std::log(X) / 3.0));
  }

  /// The gas amount relative to the initial one, X (1 without a law that moves gas).
  BUBBLY_HD double gas_content(const double* y) const { return laws.gas_content(y + 2); }

  struct Given {  // the gas pressure (and the laws' wall terms), computed beforehand
    double p;
    BUBBLY_HD double operator()(double) const { return p; }
  };

  BUBBLY_HD void rhs(double, const double* y, double* f) const {
    const double R = y[0], Rdot = y[1];
    const WallState w{R, Rdot, gas_pressure(y), core.liquid_density(R)};
    f[0] = Rdot;
    f[1] = core.acceleration(R, Rdot, Given{w.p_g + laws.wall_pressure(w, y + 2)});
    laws.rhs(w, y + 2, f + 2);
  }

  /// Forward differences, column k stepped by sqrt(eps) max(|y_k|, typical_k): accurate to
  /// about 1e-8 relative, which is what the Rosenbrock method and CVODE's Newton iteration need
  /// of a Jacobian here (the laws need no derivatives of their own).
  BUBBLY_HD void jacobian(double t, const double* y, double* J) const {
    double f0[size], f1[size], yk[size];
    rhs(t, y, f0);
    for (int k = 0; k < size; ++k) yk[k] = y[k];
    for (int k = 0; k < size; ++k) {
      const double a = std::fabs(y[k]) > typical[k] ? std::fabs(y[k]) : typical[k];
      const double step = 1.4901161193847656e-08 * a;  // sqrt(eps)
      yk[k] = y[k] + step;
      const double dk = yk[k] - y[k];  // the step as represented
      rhs(t, yk, f1);
      for (int i = 0; i < size; ++i) J[i * size + k] = (f1[i] - f0[i]) / dk;
      yk[k] = y[k];
    }
  }

  BUBBLY_HD bool admissible(const double* y) const {
    return core.admissible(y) && laws.admissible(y + 2);
  }
};

/// No laws: the IKW particle itself, with the helpers the framework asks of every system.
template <>
struct BubbleSystem<> : IkwParticleSystem {
  static constexpr int extra = 0;

  template <class AllParams>
  static BubbleSystem make(const IkwParams& p, const AllParams&, double rho) {
    return {IkwParticleSystem::make(p, rho)};
  }
  void initial_state(double R0, double Rdot0, double* y) const {
    y[0] = R0;
    y[1] = Rdot0;
  }
  void scales(double* s) const {
    s[0] = gas.R0;
    s[1] = 1.0;
  }
  BUBBLY_HD double gas_pressure(const double* y) const {
    return polytropic_gas_pressure(gas, y[0]);
  }
  BUBBLY_HD double gas_content(const double*) const { return 1.0; }
};

/// The IKW particle of any system (the closure's K, p and signal speed).
inline const IkwParticleSystem& core_of(const BubbleSystem<>& s) { return s; }
template <class... Laws>
const IkwParticleSystem& core_of(const BubbleSystem<Laws...>& s) {
  return s.core;
}

}  // namespace bubbly
