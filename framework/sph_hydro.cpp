#include "framework/sph_hydro.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <vector>

#include "framework/cell_list.hpp"
#include "framework/errors.hpp"
#include "physics/kernels.hpp"
#include "physics/sph_boundaries.hpp"
#include "physics/sph_equations.hpp"
#include "physics/sph_time_step.hpp"

namespace bubbly {

SphSettings SphSettings::from_scene(const Scene& scene) {
  SphSettings s;
  s.dimension = static_cast<int>(scene.integer("sph.dimension"));
  s.length = scene.real("sph.length");
  s.spacing = scene.real("sph.spacing");
  s.h_factor = scene.real("sph.h_factor");
  s.kernel = scene.string("sph.kernel");
  s.density = scene.string("sph.density");
  s.time_integrator = scene.string("sph.time_integrator");
  s.kernel_correction = scene.string("sph.kernel_correction");
  s.left_boundary = scene.string("sph.left_boundary");
  s.surface_pressure = scene.string("sph.surface_pressure");
  s.cfl = scene.real("sph.cfl");
  s.alpha = scene.real("sph.alpha");
  s.beta = scene.real("sph.beta");
  s.p_initial = scene.real("sph.p_initial");
  s.p_ambient = scene.real("sph.p_ambient");
  s.threads = static_cast<int>(scene.integer("threads"));
  const double cells = s.length / s.spacing;
  if (std::abs(cells - std::round(cells)) > 1e-6 * cells)
    scene.fail("sph.spacing", fmt::format("the layer length {:g} m must be a whole number of "
                                          "spacings; {:g} m gives {:.4f}",
                                          s.length, s.spacing, cells));
  if (std::round(cells) < 2) scene.fail("sph.spacing", "the layer needs at least two particles");
  if (s.dimension != 1)
    scene.fail("sph.dimension",
               "only 1D layers are built so far (the SPH code is "
               "dimension-generic; 2D/3D scene geometry is not yet written)");
  return s;
}

namespace {

template <int D, class Kernel>
class SphHydro final : public SphOperator {
 public:
  SphHydro(const SphSettings& s, Closure& closure)
      : s_(s), closure_(closure), h_(s.h_factor * s.spacing) {
    n_ = static_cast<std::size_t>(std::llround(s.length / s.spacing));
    radius_ = Kernel::support * h_;
    av_ = {s.alpha, s.beta, 0.01};
    m1_ = lattice_first_moment();
    m0_ = lattice_zeroth_moment();
    const bool correct = s.kernel_correction == "lattice";
    grad_scale_ = correct ? 1.0 / m1_ : 1.0;
    value_scale_ = correct ? 1.0 / m0_ : 1.0;
    rule_ = {h_, 1.0 / h_, grad_scale_ * Kernel::norm * detail::inverse_h_power<D>(h_) / h_,
             radius_ * radius_, av_};
    summation_ = s.density == "summation";
    verlet_ = s.time_integrator == "verlet";
    wall_ = s.left_boundary == "wall";
    outer_only_ = s.surface_pressure == "outer";
  }

  std::string name() const override { return "sph"; }

  std::vector<FieldUse> fields() const override {
    return {{{"x", "m", D, true, "position", true}, Access::write},
            {{"v", "m/s", D, true, "velocity", true}, Access::write},
            {{"m", "kg", 1, true, "particle mass (per unit area in 1D)"}, Access::write},
            {{"rho", "kg/m^3", 1, true, "mixture density"}, Access::write},
            {{"p", "Pa", 1, true, "pressure of the medium (absolute)"}, Access::read},
            {{"c", "m/s", 1, false, "signal speed"}, Access::read}};
  }

  void bind(ParticleStore& store) override {
    x_ = store.data("x");
    v_ = store.data("v");
    m_ = store.data("m");
    rho_ = store.data("rho");
    p_ = store.data("p");
    c_ = store.data("c");
    acc_.assign(n_ * D, 0.0);
    drho_.assign(n_, 0.0);
    neighbours_.assign(n_, 0);
    pr2_.assign(n_, 0.0);
    inv_rho2_.assign(n_, 0.0);
    x0_.assign(n_ * D, 0.0);
    v0_.assign(n_ * D, 0.0);
    rho0_.assign(n_, 0.0);
  }

  std::size_t particle_count() const override { return n_; }
  double smoothing_length() const override { return h_; }
  double wall_impulse() const override { return impulse_; }
  double ambient_impulse() const override { return ambient_impulse_; }
  double lattice_gradient_moment() const override { return m1_; }

  void initialise(double /*t0*/) override {
    const double rho1 = closure_.equilibrium_density(s_.p_initial);
    const double volume = std::pow(s_.spacing, D);
    for (std::size_t i = 0; i < n_; ++i) {
      x_[i] = (static_cast<double>(i) + 0.5) * s_.spacing;
      for (int k = 1; k < D; ++k) x_[k * n_ + i] = 0.0;
      for (int k = 0; k < D; ++k) v_[k * n_ + i] = 0.0;
      rho_[i] = rho1;
      m_[i] = rho1 * volume;
    }
    update_pressure();
    cmax_ = 0.0;
    for (std::size_t i = 0; i < n_; ++i) cmax_ = std::max(cmax_, c_[i]);
    impulse_ = ambient_impulse_ = ambient_work_ = 0.0;
    have_rates_ = false;
    mu_max_ = 0.0;
    stale_ = false;
  }

  /// The CFL bound with the artificial viscosity's share of the signal speed (Monaghan, Annu.
  /// Rev. Astron. Astrophys. 30 (1992) 543): dt = cfl h / (c + 0.6 (alpha c +
  /// beta max mu)), taken over the whole layer at the last midpoint state (it moves by a
  /// fraction of a percent over a step). The viscous term is not optional: on the sound
  /// speed alone at cfl 0.3 the separation of the particles near the wall in the seed scene
  /// came out in a different order from the converged one (docs/sph-formulation.md).
  double stable_step() const override { return sph_stable_step(s_.cfl, h_, cmax_, mu_max_, av_); }

  /// The steps leave p (and summation density) at the midpoint state, which is all the
  /// dynamics needs; bring them to the end state before anyone reads the fields.
  void synchronise() override {
    if (!stale_) return;
    if (summation_) summation_density(rho_);
    update_pressure();
    stale_ = false;
  }

  void advance(double /*t*/, double dt) override {
    if (verlet_)
      step_verlet(dt);
    else
      step_predictor_corrector(dt);
  }

  void finish_step(double t) override {
    stale_ = true;
    if (!invalid_) return;  // the corrector loops flag a bad state; find out who and what
    for (std::size_t i = 0; i < n_; ++i) {
      if (!(rho_[i] > 0.0) || !std::isfinite(rho_[i]))
        throw RunFailure({static_cast<long>(i), t, "rho", fmt::format("density {}", rho_[i])});
      for (int k = 0; k < D; ++k)
        if (!std::isfinite(v_[k * n_ + i]) || !std::isfinite(x_[k * n_ + i]))
          throw RunFailure({static_cast<long>(i), t, "v", "non-finite velocity or position"});
    }
  }

  void sums(Sums& out) const override {
    // With the ambient on the outer boundary only, its work is accounted where it is done
    // (W_ambient); with gauge pressure it is in the elastic energy, relative to p_ambient.
    const double energy_reference = outer_only_ ? 0.0 : s_.p_ambient;
    double mass = 0, mom = 0, kin = 0, elastic = 0;
    for (std::size_t i = 0; i < n_; ++i) {
      double v2 = 0;
      for (int k = 0; k < D; ++k) v2 += v_[k * n_ + i] * v_[k * n_ + i];
      mass += m_[i];
      mom += m_[i] * v_[i];
      kin += 0.5 * m_[i] * v2;
      elastic += m_[i] * closure_.specific_energy(i, energy_reference);
    }
    LayerSums{mass, mom, impulse_, ambient_impulse_, ambient_work_, kin, elastic}.append_to(out);
  }

  void summation_density(double* out) const override {
    CellList<D> cells;
    cells.build(x_, n_, radius_);
    kernel_sum(cells, m_, nullptr, out);
  }

  void interpolate(const double* f, double* out) const override {
    CellList<D> cells;
    cells.build(x_, n_, radius_);
    std::vector<double> volume(n_);
    for (std::size_t i = 0; i < n_; ++i) volume[i] = m_[i] / rho_[i];
    kernel_sum(cells, volume.data(), f, out);
  }

  const int* neighbour_counts() const override { return neighbours_.data(); }
  const double* density_rate() const override { return drho_.data(); }
  const double* acceleration() const override { return acc_.data(); }
  SphLayerConstants layer_constants() const override {
    return {rule_.h, rule_.inv_h, rule_.grad_const, rule_.r2max, rule_.av, radius_};
  }
  SphRunState run_state() const override {
    return {cmax_, mu_max_, impulse_, ambient_impulse_, ambient_work_, have_rates_};
  }
  void set_run_state(const SphRunState& r) override {
    cmax_ = r.c_max;
    mu_max_ = r.mu_max;
    impulse_ = r.wall_impulse;
    ambient_impulse_ = r.ambient_impulse;
    ambient_work_ = r.ambient_work;
    have_rates_ = false;
    stale_ = false;
  }
  void take_rates(const SphRunState& r, const double* acc, const double* drho,
                  const int* neighbours) override {
    if (D != 1) throw std::logic_error("take_rates: the rates of a 1D layer only");
    set_run_state(r);
    std::copy(acc, acc + n_, acc_.begin());
    std::copy(drho, drho + n_, drho_.begin());
    std::copy(neighbours, neighbours + n_, neighbours_.begin());
    have_rates_ = r.have_rates;
  }

  /// The last sweep's rates (the predictor starts from them), its neighbour counts (the gas
  /// phase reads them), the step bound's inputs, the impulse and work integrals, the flags.
  /// The other buffers are rewritten before they are read in every step.
  void save(CheckpointWriter& out) const override {
    out.reals("acc", acc_);
    out.reals("drho", drho_);
    out.integers("neighbours", neighbours_);
    out.reals("pr2", pr2_);
    out.reals("inv_rho2", inv_rho2_);
    out.reals("scalars", {cmax_, mu_max_, impulse_, wall_force_, ambient_impulse_, ambient_force_,
                          ambient_work_, ambient_power_});
    out.integers("flags", std::vector<int>{have_rates_, stale_, invalid_});
  }

  void restore(const CheckpointReader& in) override {
    in.reals("acc", acc_.data(), acc_.size());
    in.reals("drho", drho_.data(), drho_.size());
    neighbours_ = in.integers_as<int>("neighbours", 0, std::numeric_limits<int>::max(), n_);
    in.reals("pr2", pr2_.data(), pr2_.size());
    in.reals("inv_rho2", inv_rho2_.data(), inv_rho2_.size());
    double v[8];
    in.reals("scalars", v, 8);
    cmax_ = v[0], mu_max_ = v[1], impulse_ = v[2], wall_force_ = v[3], ambient_impulse_ = v[4],
    ambient_force_ = v[5], ambient_work_ = v[6], ambient_power_ = v[7];
    const auto flags = in.integers_as<int>("flags", 0, 1, 3);
    have_rates_ = flags[0] != 0, stale_ = flags[1] != 0, invalid_ = flags[2] != 0;
  }

 private:
  // --- the lattice moments of model.md §7 -------------------------------------------------
  // M1 = -sum_k dx^D (k0 dx) dW/dx0(k dx) over the initial lattice: the factor by which the
  // discrete gradient of a linear field (and so the wall's force) is off. Exactly 1 in the
  // continuum limit, but a lattice sum that does not converge under refinement.
  template <typename Fn>
  double lattice_sum(Fn&& term) const {
    const int reach = static_cast<int>(std::ceil(radius_ / s_.spacing));
    const double vol = std::pow(s_.spacing, D);
    double sum = 0.0;
    int k[3] = {-reach, -reach, -reach};
    while (true) {
      double r2 = 0.0;
      for (int a = 0; a < D; ++a) r2 += (k[a] * s_.spacing) * (k[a] * s_.spacing);
      sum += vol * term(std::sqrt(r2), k[0] * s_.spacing);
      int a = 0;
      while (a < D && ++k[a] > reach) k[a] = -reach, ++a;
      if (a == D) break;
    }
    return sum;
  }
  double lattice_first_moment() const {
    return lattice_sum([&](double r, double x0) {
      return r > 0.0 ? -x0 * Kernel::derivative(r, h_) * x0 / r : 0.0;
    });
  }
  double lattice_zeroth_moment() const {
    return lattice_sum([&](double r, double) { return Kernel::value(r, h_); });
  }

  // --- state -------------------------------------------------------------------------------
  void update_pressure() { closure_.evaluate(n_); }

  /// Pressure and density at the current positions, for a momentum sweep; the fastest
  /// signal speed on the way.
  void prepare_momentum(const CellList<D>& cells) {
    if (summation_) summation_into(cells, rho_);
    update_pressure();
    // The pressure the pair force is written in: gauge (p - p_a, so that every free surface
    // feels p_a) or absolute (a surface feels nothing, and p_a is applied to the outer one).
    const double reference = outer_only_ ? 0.0 : s_.p_ambient;
    double cmax = 0.0;
#pragma omp parallel for num_threads(s_.threads) schedule(static) reduction(max : cmax)
    for (std::size_t i = 0; i < n_; ++i) {
      const double inv_rho2 = 1.0 / (rho_[i] * rho_[i]);
      pr2_[i] = (p_[i] - reference) * inv_rho2;
      inv_rho2_[i] = inv_rho2;
      cmax = std::max(cmax, c_[i]);
    }
    cmax_ = cmax;
  }

  // Predictor-corrector (midpoint) with one neighbour sweep per step: the midpoint state is
  // predicted with the rates of the previous midpoint, the step is taken with the rates there.
  void step_predictor_corrector(double dt) {
    CellList<D>& cells = cells_;
    if (!have_rates_) {
      cells.build(x_, n_, radius_);
      prepare_momentum(cells);
      sweep<true, true>(cells);
      have_rates_ = true;
    }
    const double half = 0.5 * dt;
#pragma omp parallel for num_threads(s_.threads) schedule(static)
    for (std::size_t i = 0; i < n_; ++i) {
      for (int k = 0; k < D; ++k) {
        const std::size_t j = k * n_ + i;
        midpoint_predict(x_[j], v_[j], x0_[j], v0_[j], acc_[j], half);
      }
      rho0_[i] = rho_[i];
      if (!summation_) rho_[i] += half * drho_[i];
    }
    cells.build(x_, n_, radius_);
    prepare_momentum(cells);
    sweep<true, true>(cells);
    impulse_ += dt * wall_force_;
    ambient_impulse_ += dt * ambient_force_;
    ambient_work_ += dt * ambient_power_;
    bool invalid = false;
#pragma omp parallel for num_threads(s_.threads) schedule(static) reduction(|| : invalid)
    for (std::size_t i = 0; i < n_; ++i) {
      for (int k = 0; k < D; ++k) {
        const std::size_t j = k * n_ + i;
        midpoint_correct(x_[j], v_[j], x0_[j], v0_[j], acc_[j], dt, half);
      }
      if (!summation_) rho_[i] = rho0_[i] + dt * drho_[i];
      invalid = invalid || !sph_admissible(rho_[i], v_[i]);
    }
    invalid_ = invalid;
  }

  // Velocity-Verlet in drift-kick-drift form, with the density drifted like a position: a
  // symplectic scheme for the acoustic part (rho and v are conjugate there), at the price of
  // two neighbour sweeps per step (continuity at the ends, momentum at the midpoint).
  void step_verlet(double dt) {
    CellList<D>& cells = cells_;
    const double half = 0.5 * dt;
    if (!have_rates_ && !summation_) {
      cells.build(x_, n_, radius_);
      sweep<false, true>(cells);
    }
    have_rates_ = true;
#pragma omp parallel for num_threads(s_.threads) schedule(static)
    for (std::size_t i = 0; i < n_; ++i) {
      for (int k = 0; k < D; ++k) x_[k * n_ + i] += half * v_[k * n_ + i];
      if (!summation_) rho_[i] += half * drho_[i];
    }
    // The viscous force depends on the velocity: evaluated at v_n the kick would be a forward
    // Euler step and the scheme first order. Evaluate it at the midpoint velocity, predicted
    // with the previous kick's acceleration (an O(dt^2) error in an O(dt) kick).
    std::copy(v_, v_ + n_ * D, v0_.begin());
#pragma omp parallel for num_threads(s_.threads) schedule(static)
    for (std::size_t j = 0; j < n_ * D; ++j) v_[j] += half * acc_[j];
    cells.build(x_, n_, radius_);
    prepare_momentum(cells);
    sweep<true, false>(cells);
    impulse_ += dt * wall_force_;
    ambient_impulse_ += dt * ambient_force_;
    ambient_work_ += dt * ambient_power_;
#pragma omp parallel for num_threads(s_.threads) schedule(static)
    for (std::size_t i = 0; i < n_; ++i)
      for (int k = 0; k < D; ++k) {
        const std::size_t j = k * n_ + i;
        v_[j] = v0_[j] + dt * acc_[j];
        x_[j] += half * v_[j];
      }
    bool invalid = false;
    if (!summation_) {
      cells.build(x_, n_, radius_);
      sweep<false, true>(cells);
#pragma omp parallel for num_threads(s_.threads) schedule(static) reduction(|| : invalid)
      for (std::size_t i = 0; i < n_; ++i) {
        rho_[i] += half * drho_[i];
        invalid = invalid || !sph_admissible(rho_[i], v_[i]);
      }
    } else {
      for (std::size_t i = 0; i < n_; ++i) invalid = invalid || !sph_admissible(rho_[i], v_[i]);
    }
    invalid_ = invalid;
  }

  // --- neighbour sweeps --------------------------------------------------------------------
  // The pair terms are physics/sph_equations.hpp's, the boundary terms
  // physics/sph_boundaries.hpp's: the GPU backend calls the same functions.
  template <bool Momentum, bool Continuity>
  inline void interact(const SphSelf& si, const double* dx, const double* dv, double r2, double mj,
                       double rhoj, double pr2j, double cj, double* a, double& drho,
                       double& mu_max) const {
    sph_pair_rates<Momentum, Continuity>(rule_, si, dx, dv, r2, mj, rhoj, pr2j, cj, a, drho,
                                         mu_max);
  }

  template <bool Momentum, bool Continuity>
  void sweep(const CellList<D>& cells) {
    const double r2max = radius_ * radius_;
    const std::size_t n = n_;
    const double* __restrict x = x_;
    const double* __restrict v = v_;
    const double* __restrict m = m_;
    const double* __restrict rho = rho_;
    const double* __restrict pr2 = pr2_.data();
    const double* __restrict c = c_;
    double* __restrict acc = acc_.data();
    double* __restrict drho_out = drho_.data();
    int* __restrict count_out = neighbours_.data();
    double mu_max = 0.0;
#pragma omp parallel for num_threads(s_.threads) schedule(static) reduction(max : mu_max)
    for (std::size_t i = 0; i < n; ++i) {
      double a[D] = {};
      double drho = 0.0;
      double xi[D], vi[D];
      for (int k = 0; k < D; ++k) xi[k] = x[k * n + i], vi[k] = v[k * n + i];
      const SphSelf si{rho[i], pr2[i], c[i]};
      int count = 0;
      cells.for_each_candidate(x, i, [&](std::size_t j) {
        double dx[D], r2 = 0.0;
        for (int k = 0; k < D; ++k) {
          dx[k] = xi[k] - x[k * n + j];
          r2 += dx[k] * dx[k];
        }
        if (r2 >= r2max || j == i) return;
        ++count;
        double dv[D];
        for (int k = 0; k < D; ++k) dv[k] = vi[k] - v[k * n + j];
        interact<Momentum, Continuity>(si, dx, dv, r2, m[j], rho[j], pr2[j], c[j], a, drho, mu_max);
      });
      if constexpr (Momentum) {
        for (int k = 0; k < D; ++k) acc[k * n + i] = a[k];
        count_out[i] = count;
      }
      if constexpr (Continuity) drho_out[i] = drho;
    }
    if constexpr (Momentum) mu_max_ = mu_max;
    if (wall_) wall_sweep<Momentum, Continuity>(cells);
    if constexpr (Momentum)
      if (outer_only_) outer_surface_sweep(cells);
  }

  /// The ambient pressure on the outer free boundary only: the term a gauge pressure p_a
  /// would add, p_a sum_j m_j (1/rho_i^2 + 1/rho_j^2) grad_i W_ij, which is non-zero only where
  /// a particle's neighbourhood is one-sided, applied to the particles within the kernel's
  /// reach of the outermost one. Gaps that open inside the layer (sealed voids in 1D) then
  /// hold no ambient pressure. Its sum is the ambient's force on the layer.
  void outer_surface_sweep(const CellList<D>& cells) {
    const std::size_t n = n_;
    double x_hi = x_[0], x_lo = x_[0];
    for (std::size_t i = 1; i < n; ++i) {
      x_hi = std::max(x_hi, x_[i]);
      x_lo = std::min(x_lo, x_[i]);
    }
    const double r2max = radius_ * radius_;
    const double pa = s_.p_ambient;
    double force = 0.0, power = 0.0;
    // A lone particle has no one-sided neighbourhood for the term above to act through, yet
    // if it is the outermost one the ambient still presses on it: a slab of area spacing^(D-1)
    // (per unit area in 1D) with p_a on its outer face and nothing but the sealed gap behind.
    // Without this the ambient would stop acting on the layer the moment its surface particle
    // flew off alone.
    const double face = std::pow(s_.spacing, D - 1);
    for (std::size_t i = 0; i < n; ++i) {
      // The outer boundaries: the free end, and the other end when there is no wall.
      const bool at_hi = x_[i] >= x_hi - radius_, at_lo = !wall_ && x_[i] <= x_lo + radius_;
      if (!at_hi && !at_lo) continue;
      double a[D] = {};
      if (neighbours_[i] == 0) {
        // Only the outermost particle itself can be lone and within reach of the end.
        a[0] = lone_surface_acceleration(pa, face, m_[i], at_hi);
        acc_[i] += a[0];
        power += m_[i] * a[0] * v_[i];
        force += m_[i] * a[0];
        continue;
      }
      cells.for_each_candidate(x_, i, [&](std::size_t j) {
        double dx[D], r2 = 0.0;
        for (int k = 0; k < D; ++k) {
          dx[k] = x_[k * n + i] - x_[k * n + j];
          r2 += dx[k] * dx[k];
        }
        if (r2 >= r2max || j == i) return;
        ambient_surface_pair(rule_, pa, m_[j], inv_rho2_[i], inv_rho2_[j], dx, r2, a);
      });
      for (int k = 0; k < D; ++k) {
        acc_[k * n + i] += a[k];
        power += m_[i] * a[k] * v_[k * n + i];
      }
      force += m_[i] * a[0];
    }
    ambient_force_ = force;
    ambient_power_ = power;
  }

  /// Mirror particles: the image of every particle within the support of the wall x0 = 0,
  /// with the normal velocity reversed. Their pull on the layer is the wall's force.
  template <bool Momentum, bool Continuity>
  void wall_sweep(const CellList<D>& cells) {
    const std::size_t n = n_;
    find_near_wall(cells, near_);
    const double r2max = radius_ * radius_;
    double force = 0.0;
    for (std::size_t i : near_) {
      double a[D] = {};
      double drho = 0.0;
      const SphSelf si{rho_[i], pr2_[i], c_[i]};
      for (std::size_t j : near_) {
        double dx[D], dv[D], r2 = 0.0;
        for (int k = 0; k < D; ++k) {
          const double xj = mirror_component(k, x_[k * n + j]);
          const double vj = mirror_component(k, v_[k * n + j]);
          dx[k] = x_[k * n + i] - xj;
          dv[k] = v_[k * n + i] - vj;
          r2 += dx[k] * dx[k];
        }
        if (r2 >= r2max) continue;
        if constexpr (Momentum) ++neighbours_[i];
        // The bound is taken over the layer's own pairs (the mirror pairs are left out).
        double mirror_mu = 0.0;
        interact<Momentum, Continuity>(si, dx, dv, r2, m_[j], rho_[j], pr2_[j], c_[j], a, drho,
                                       mirror_mu);
      }
      if constexpr (Momentum) {
        for (int k = 0; k < D; ++k) acc_[k * n + i] += a[k];
        force += m_[i] * a[0];
      }
      if constexpr (Continuity) drho_[i] += drho;
    }
    if constexpr (Momentum) wall_force_ = force;
  }

  /// The particles within the kernel's reach of the wall: those with mirror images.
  void find_near_wall(const CellList<D>& cells, std::vector<std::size_t>& near) const {
    near.clear();
    cells.for_each_below(radius_, [&](std::size_t j) {
      if (x_[j] < radius_) near.push_back(j);
    });
  }

  /// out_i = sum_j w_j f_j W_ij / M0 over neighbours, self and mirror images: summation
  /// density with w = m and no f (f = 1); the interpolant with w = m/rho.
  void kernel_sum(const CellList<D>& cells, const double* w, const double* f, double* out) const {
    const double r2max = radius_ * radius_;
    const std::size_t n = n_;
    std::vector<double> result(n);
    std::vector<std::size_t> near;
    if (wall_) find_near_wall(cells, near);
#pragma omp parallel for num_threads(s_.threads) schedule(static)
    for (std::size_t i = 0; i < n; ++i) {
      double sum = 0.0;
      cells.for_each_candidate(x_, i, [&](std::size_t j) {
        double r2 = 0.0;
        for (int k = 0; k < D; ++k) {
          const double d = x_[k * n + i] - x_[k * n + j];
          r2 += d * d;
        }
        if (r2 < r2max) sum += w[j] * (f ? f[j] : 1.0) * Kernel::value(std::sqrt(r2), h_);
      });
      if (wall_ && x_[i] < radius_)
        for (std::size_t j : near) {
          double r2 = 0.0;
          for (int k = 0; k < D; ++k) {
            const double d = x_[k * n + i] - (k == 0 ? -x_[j] : x_[k * n + j]);
            r2 += d * d;
          }
          if (r2 < r2max) sum += w[j] * (f ? f[j] : 1.0) * Kernel::value(std::sqrt(r2), h_);
        }
      result[i] = sum * value_scale_;
    }
    std::copy(result.begin(), result.end(), out);
  }

  void summation_into(const CellList<D>& cells, double* out) const {
    kernel_sum(cells, m_, nullptr, out);
  }

  SphSettings s_;
  Closure& closure_;
  double h_, radius_;
  std::size_t n_ = 0;
  MonaghanViscosity av_;
  double m1_ = 1.0, m0_ = 1.0, grad_scale_ = 1.0, value_scale_ = 1.0;
  SphPairRule<D, Kernel> rule_{};
  bool summation_ = false, verlet_ = false, wall_ = true, have_rates_ = false;
  bool stale_ = false, invalid_ = false;
  double cmax_ = 0.0, mu_max_ = 0.0;  ///< fastest sound speed; largest viscous mu, m/s
  double impulse_ = 0.0, wall_force_ = 0.0, ambient_impulse_ = 0.0, ambient_force_ = 0.0;
  double ambient_work_ = 0.0, ambient_power_ = 0.0;
  bool outer_only_ = false;
  double *x_ = nullptr, *v_ = nullptr, *m_ = nullptr, *rho_ = nullptr, *p_ = nullptr, *c_ = nullptr;
  std::vector<double> acc_, drho_, pr2_, inv_rho2_, x0_, v0_, rho0_;
  std::vector<int> neighbours_;
  std::vector<std::size_t> near_;
  CellList<D> cells_;  ///< rebuilt every sweep, its storage kept
};

}  // namespace

std::unique_ptr<SphOperator> make_sph_operator(const SphSettings& s, Closure& closure) {
  if (s.dimension == 1) {
    if (s.kernel == "wendland_c2") return std::make_unique<SphHydro<1, WendlandC2<1>>>(s, closure);
    return std::make_unique<SphHydro<1, CubicSpline<1>>>(s, closure);
  }
  throw std::invalid_argument(fmt::format("no SPH operator for dimension {}", s.dimension));
}

}  // namespace bubbly
