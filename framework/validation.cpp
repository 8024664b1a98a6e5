#include "framework/validation.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <numeric>

#include "framework/bubble_scene.hpp"
#include "framework/grid_scene.hpp"
#include "framework/particle_simulation.hpp"
#include "framework/registry.hpp"
#include "physics/tait.hpp"
#include "physics/tait_simple_wave.hpp"

namespace bubbly::validation {

namespace {

constexpr double pi = std::numbers::pi;
constexpr double nan = std::numeric_limits<double>::quiet_NaN();

Scene scene_from(const std::string& text) {
  const Registry registry = builtin_registry();
  return Scene::parse(text, "validation.toml", {}, registry.modules());
}

/// Least-squares slope of y against x.
double slope(const std::vector<double>& x, const std::vector<double>& y) {
  const double n = static_cast<double>(x.size());
  double sx = 0, sy = 0, sxx = 0, sxy = 0;
  for (std::size_t i = 0; i < x.size(); ++i) {
    sx += x[i], sy += y[i], sxx += x[i] * x[i], sxy += x[i] * y[i];
  }
  return (n * sxy - sx * sy) / (n * sxx - sx * sx);
}

/// Where p, scanned from the free end, last stays below the midpoint of a jump from p1 to pa.
struct HalfPoint : Observer {
  HalfPoint(const ParticleStore& s, double p_initial, double p_ambient, double layer)
      : store(s), p1(p_initial), pa(p_ambient), length(layer) {}
  void snapshot(double t) override {
    const std::size_t n = store.size();
    const double *x = store.data("x"), *p = store.data("p");
    std::vector<std::size_t> order(n);
    std::iota(order.begin(), order.end(), 0);
    std::sort(order.begin(), order.end(), [&](auto a, auto b) { return x[a] < x[b]; });
    const double half = 0.5 * (p1 + pa);
    for (std::size_t k = 1; k < n; ++k) {
      const std::size_t i = order[k - 1], j = order[k];
      if (p[i] >= half && p[j] < half) {
        const double s = (half - p[i]) / (p[j] - p[i]);
        times.push_back(t);
        depth.push_back(length - (x[i] + s * (x[j] - x[i])));
        return;
      }
    }
  }
  const ParticleStore& store;
  double p1, pa, length;
  std::vector<double> times, depth;
};

}  // namespace

double wood_speed(double K, double p, double gamma) {
  const Tait t = Tait::from(TaitParams{});
  const double rho_l = tait_density(t, p), c_l = tait_sound_speed(t, rho_l);
  const double rho = rho_l * (1.0 - K);
  return 1.0 / std::sqrt(rho * (K / (gamma * p) + (1.0 - K) / (rho_l * c_l * c_l)));
}

std::vector<WoodCase> wood_cases(bool quick) {
  // The midpoint of a step travels at the equilibrium speed once it has run many
  // bubble-resonance wavelengths; the quick versions are shorter layers at half the cells.
  if (quick)
    return {{1e-4, 0.1, 500, 2e-5, 8e-5},
            {1e-3, 0.04, 400, 2e-5, 8e-5},
            {1e-2, 0.02, 400, 4e-5, 1.4e-4}};
  return {{1e-4, 0.1, 1000, 2e-5, 8e-5},
          {1e-3, 0.04, 800, 2e-5, 8e-5},
          {1e-2, 0.02, 800, 4e-5, 1.4e-4}};
}

double wood_midpoint_speed(const WoodCase& c) {
  const double pa = 101325.0, p1 = 1.01 * pa;
  GridSimulation sim(scene_from(fmt::format(
      R"(
kind = "grid"
t_end = {t1:.17g}
times = [{t0:.17g}, {t1:.17g}]
[grid]
length = {L:.17g}
cells = {n}
p_initial = {p1:.17g}
p_ambient = {pa:.17g}
[eos]
closure = "three_stage"
[bubble]
K0 = {K0:.17g}
[integrator]
integrator = "dopri5"
rtol = 1e-6
)",
      fmt::arg("t0", c.t0), fmt::arg("t1", c.t1), fmt::arg("L", c.length), fmt::arg("n", c.cells),
      fmt::arg("p1", p1), fmt::arg("pa", pa), fmt::arg("K0", c.K0))));
  HalfPoint half(sim.store(), p1, pa, c.length);
  sim.run_quiet(&half);
  if (half.times.size() != 2) return nan;
  return (half.depth[1] - half.depth[0]) / (half.times[1] - half.times[0]);
}

double BubblyMedium::rho_l() const { return tait_density(Tait::from(TaitParams{}), p0); }
double BubblyMedium::c_l() const {
  const Tait t = Tait::from(TaitParams{});
  return tait_sound_speed(t, tait_density(t, p0));
}
double BubblyMedium::omega0() const { return std::sqrt(3.0 * gamma * p0 / (rho_l() * R0 * R0)); }
double BubblyMedium::omega_top() const {
  const double c = c_l(), w0 = omega0();
  return std::sqrt(w0 * w0 + 3.0 * K0 * c * c / (R0 * R0));
}
double BubblyMedium::k_squared(double omega) const {
  const double c = c_l(), w0 = omega0();
  return omega * omega * (1.0 / (c * c) + 3.0 * K0 / (R0 * R0 * (w0 * w0 - omega * omega)));
}

std::vector<double> dispersion_frequencies(const BubblyMedium& medium, bool quick) {
  const double f0 = medium.omega0() / (2 * pi), f_top = medium.omega_top() / (2 * pi);
  if (quick) return {0.25 * f0, 0.5 * (f0 + f_top), 1.5 * f_top};
  return {0.1 * f0, 0.25 * f0, 0.5 * f0, 0.5 * (f0 + f_top), 1.5 * f_top, 2.5 * f_top};
}

namespace {

/// Pressure at the stations, sampled at the series times inside [first, last) sample indices.
struct StationRecorder : Observer {
  StationRecorder(const ParticleStore& s, std::vector<std::size_t> c, double interval, long a,
                  long b)
      : store(s), cells(std::move(c)), dt(interval), first(a), last(b) {
    sin_sum.assign(cells.size(), 0.0);
    cos_sum.assign(cells.size(), 0.0);
  }
  void series(double t) override {
    const long k = std::lround(t / dt);
    if (k < first || k >= last) return;
    const double* p = store.data("p");
    const double phase = 2.0 * pi * static_cast<double>(k - first) / samples_per_period;
    for (std::size_t j = 0; j < cells.size(); ++j) {
      sin_sum[j] += p[cells[j]] * std::sin(phase);
      cos_sum[j] += p[cells[j]] * std::cos(phase);
    }
    ++samples;
  }
  const ParticleStore& store;
  std::vector<std::size_t> cells;
  double dt;
  long first, last, samples = 0;
  double samples_per_period = 32.0;
  std::vector<double> sin_sum, cos_sum;
};

}  // namespace

DispersionMeasurement measure_dispersion(const BubblyMedium& medium, double frequency,
                                         double cells_per_length, double extra_settle_periods) {
  DispersionMeasurement m;
  m.frequency = frequency;
  const double omega = 2 * pi * frequency, period = 1.0 / frequency;
  const double k2 = medium.k_squared(omega);
  m.k_squared_expected = k2;
  const bool propagating = k2 > 0.0;
  m.phase_speed_expected = propagating ? omega / std::sqrt(k2) : nan;
  m.decay_expected = propagating ? 0.0 : std::sqrt(-k2);

  // The length the stations span: a wavelength, or the decay length in the band.
  const double scale = propagating ? 2 * pi / std::sqrt(k2) : 1.0 / std::sqrt(-k2);
  // In the band the field is smooth over a decay length (no oscillation in depth): half the
  // cells per length resolve it as well as a wavelength is resolved outside.
  const double dx = scale / (propagating ? cells_per_length : 0.5 * cells_per_length);
  std::vector<double> depths;
  if (propagating)
    for (int j = 0; j <= 12; ++j) depths.push_back(scale * (0.5 + 0.125 * j));
  else
    for (int j = 0; j <= 10; ++j) depths.push_back(scale * (0.5 + 0.25 * j));
  const double d_max = depths.back();

  // Group velocity d omega / dk of the relation, for when the onset has crossed the stations.
  double group = 0.0;
  if (propagating) {
    const double dw = 1e-4 * omega;
    const double dk =
        std::sqrt(medium.k_squared(omega + dw)) - std::sqrt(medium.k_squared(omega - dw));
    group = 2 * dw / dk;
  }
  const double onset_periods = 4.0, window_periods = 8.0;
  double t_a = (onset_periods + 2 + extra_settle_periods) * period;
  if (propagating) t_a += d_max / group;
  const long a_periods = static_cast<long>(std::ceil(t_a / period));
  const long b_periods = a_periods + static_cast<long>(window_periods);
  const double t_b = static_cast<double>(b_periods) * period;
  // Nothing the wall reflects may be back at a station before t_b: no signal outruns the
  // frozen sound speed of the mixture, c_l / (1 - K) (model.md §7), nor the group velocity.
  const double c_fast = 1.1 * std::max(medium.c_l() / (1.0 - medium.K0), group);
  const double length = 0.5 * (c_fast * t_b + d_max);
  const long cells = static_cast<long>(std::ceil(length / dx));
  m.cells = cells;
  m.length = static_cast<double>(cells) * dx;

  std::vector<std::size_t> station_cells;
  std::vector<double> station_depths;
  for (double d : depths) {
    const long from_end = static_cast<long>(std::floor(d / dx));
    station_cells.push_back(static_cast<std::size_t>(cells - 1 - from_end));
    station_depths.push_back((static_cast<double>(from_end) + 0.5) * dx);
  }

  const double samples_per_period = 32.0;
  const double interval = period / samples_per_period;
  GridSimulation sim(scene_from(fmt::format(
      R"(
kind = "grid"
t_end = {t_end:.17g}
dt_out = {dt_out:.17g}
[grid]
length = {L:.17g}
cells = {n}
p_initial = {p0:.17g}
p_ambient = {p0:.17g}
drive_amplitude = {A:.17g}
drive_frequency = {f:.17g}
drive_onset = {onset:.17g}
[eos]
closure = "three_stage"
[bubble]
K0 = {K0:.17g}
R0 = {R0:.17g}
gamma = {gamma:.17g}
[integrator]
integrator = "dopri5"
rtol = 1e-9
)",
      fmt::arg("t_end", t_b), fmt::arg("dt_out", interval), fmt::arg("L", m.length),
      fmt::arg("n", cells), fmt::arg("p0", medium.p0), fmt::arg("A", 1e-2 * medium.p0),
      fmt::arg("f", frequency), fmt::arg("onset", onset_periods), fmt::arg("K0", medium.K0),
      fmt::arg("R0", medium.R0), fmt::arg("gamma", medium.gamma))));
  StationRecorder rec(sim.store(), station_cells, interval,
                      a_periods * static_cast<long>(samples_per_period),
                      b_periods * static_cast<long>(samples_per_period));
  rec.samples_per_period = samples_per_period;
  sim.run_quiet(&rec);

  // Lock-in: p ~ A exp(-alpha d) sin(omega t - k d), so the phase of the projection falls by
  // k per metre of depth and the log of its amplitude by alpha.
  std::vector<double> phase, log_amplitude;
  for (std::size_t j = 0; j < station_cells.size(); ++j) {
    phase.push_back(std::atan2(rec.cos_sum[j], rec.sin_sum[j]));
    log_amplitude.push_back(
        0.5 * std::log(rec.sin_sum[j] * rec.sin_sum[j] + rec.cos_sum[j] * rec.cos_sum[j]));
  }
  for (std::size_t j = 1; j < phase.size(); ++j) {  // unwrap: stations less than pi apart
    while (phase[j] - phase[j - 1] > pi) phase[j] -= 2 * pi;
    while (phase[j] - phase[j - 1] < -pi) phase[j] += 2 * pi;
  }
  const double k_real = -slope(station_depths, phase);
  m.phase_speed = omega / k_real;
  m.decay_rate = -slope(station_depths, log_amplitude);
  m.amplitude_ratio = std::exp(log_amplitude.back() - log_amplitude.front());
  m.depth_span = station_depths.back() - station_depths.front();
  return m;
}

namespace {

/// The time of the smallest sampled R, refined by the parabola through it and its neighbours.
double time_of_minimum(const std::vector<BubbleSample>& s) {
  std::size_t k = 1;
  for (std::size_t i = 1; i + 1 < s.size(); ++i)
    if (s[i].R < s[k].R) k = i;
  const double h = s[k + 1].t - s[k].t;
  const double a = s[k - 1].R, b = s[k].R, c = s[k + 1].R;
  return s[k].t + 0.5 * h * (a - c) / (a - 2 * b + c);
}

/// Mean period from the downward zero crossings of R' (linear interpolation).
double mean_period(const std::vector<BubbleSample>& s) {
  std::vector<double> crossings;
  for (std::size_t i = 1; i < s.size(); ++i)
    if (s[i - 1].Rdot > 0 && s[i].Rdot <= 0)
      crossings.push_back(s[i - 1].t +
                          (s[i].t - s[i - 1].t) * s[i - 1].Rdot / (s[i - 1].Rdot - s[i].Rdot));
  if (crossings.size() < 2) return nan;
  return (crossings.back() - crossings.front()) / static_cast<double>(crossings.size() - 1);
}

Check match(std::string c, std::string q, std::string unit, double measured, double expected,
            double tolerance) {
  return {std::move(c), std::move(q), std::move(unit), measured, expected, tolerance};
}

std::vector<Check> rayleigh_case(bool quick) {
  // cases/rayleigh_collapse.toml: 1 mm, 1 Pa of gas, 1 bar. Rayleigh (1917): t_c = xi R0
  // sqrt(rho/dp), xi = sqrt(3/2) B(5/6, 1/2)/3 = 0.91468; the gas (p_g0/dp = 1e-5) delays it
  // by 0.001% (verification.md).
  const double R0 = 1e-3, rho = 1000.0, dp = 1e5;
  const double xi =
      std::sqrt(1.5) * std::tgamma(5.0 / 6) * std::tgamma(0.5) / std::tgamma(4.0 / 3) / 3;
  const double t_c = xi * R0 * std::sqrt(rho / dp);
  std::vector<Check> out;
  for (const char* method : {"dopri5", "rosenbrock", "cvode"}) {
    BubbleSimulation sim(scene_from(fmt::format(R"(
kind = "bubble"
t_end = {:.17g}
dt_out = {:.17g}
[bubble]
law = "rayleigh"
R0 = 1e-3
p_gas0 = 1.0
p_inf = 1e5
rho_l = 1000.0
gamma = 1.4
[integrator]
integrator = "{}"
rtol = {}
)",
                                                1.05 * t_c, t_c / (quick ? 2000 : 20000), method,
                                                quick ? "1e-8" : "1e-10")));
    const BubbleResult r = sim.solve();
    const double t_min = r.ok() ? time_of_minimum(r.samples) : nan;
    out.push_back(match("Rayleigh collapse", fmt::format("t_min ({})", method), "us", 1e6 * t_min,
                        1e6 * t_c, 2e-3));
  }
  return out;
}

std::vector<Check> minnaert_case(bool quick) {
  // cases/minnaert.toml: a 10 um bubble at 1 atm kicked by R' = 0.02 m/s; Minnaert (1933):
  // omega0 = sqrt(3 gamma p0 / rho) / R0, with and without surface tension (Brennen 1995,
  // ch. 4: omega0^2 = [3 gamma (p0 + 2 sigma/R0) - 2 sigma/R0] / (rho R0^2)).
  const double R0 = 10e-6, rho = 1000.0, p0 = 101325.0, gamma = 1.4;
  std::vector<Check> out;
  for (double sigma : {0.0, 0.0728}) {
    const double w0 =
        std::sqrt((3 * gamma * (p0 + 2 * sigma / R0) - 2 * sigma / R0) / (rho * R0 * R0));
    const double T0 = 2 * pi / w0;
    BubbleSimulation sim(scene_from(fmt::format(R"(
kind = "bubble"
t_end = {:.17g}
dt_out = {:.17g}
[bubble]
law = "rayleigh_plesset"
R0 = 10e-6
Rdot0 = 0.02
p_inf = 101325.0
rho_l = 1000.0
gamma = 1.4
sigma = {}
[integrator]
integrator = "dopri5"
rtol = 1e-10
)",
                                                10.5 * T0, T0 / (quick ? 200 : 2000), sigma)));
    const BubbleResult r = sim.solve();
    out.push_back(match("Minnaert", fmt::format("period (sigma = {:g} N/m)", sigma), "us",
                        1e6 * (r.ok() ? mean_period(r.samples) : nan), 1e6 * T0, 2e-3));
  }
  return out;
}

std::vector<Check> release_case(bool quick) {
  // The seed layer without bubbles against the exact simple wave of the Tait law (model.md
  // §5; physics/tait_simple_wave.hpp): the plateau 2-8 mm from the free boundary at 10 us.
  const double length = 0.05, t_end = 1e-5, p1 = 1.519875e7, pa = 101325.0;
  const double spacing = length / (quick ? 1000 : 2000);
  ParticleSimulation sim(scene_from(fmt::format(R"(
kind = "sph"
t_end = {:.17g}
[sph]
length = {:.17g}
spacing = {:.17g}
p_initial = {:.17g}
p_ambient = {:.17g}
[eos]
closure = "tait"
)",
                                                t_end, length, spacing, p1, pa)));
  sim.run_quiet();
  const TaitRelease exact = TaitRelease::from(tait_from_scene(sim.scene()), p1, pa);
  const double *x = sim.store().data("x"), *v = sim.store().data("v");
  double plateau = 0;
  long count = 0;
  for (std::size_t i = 0; i < sim.store().size(); ++i)
    if (length - x[i] > 0.002 && length - x[i] < 0.008) plateau += v[i], ++count;
  return {match("release fan (K0 = 0)", "plateau velocity at 10 us", "m/s",
                plateau / static_cast<double>(count), exact.u_out, 1e-2)};
}

std::vector<Check> wall_case(bool quick) {
  // The seed scene (model.md §5): before the wave reaches the wall the layer's momentum grows
  // as (p1 - pa) t, so the mass-mean velocity at 10 us is 3.00 m/s (to 0.5%, model.md §7), and
  // the momentum equals the impulses applied to round-off.
  const double length = 0.05, t_end = 1e-5, p1 = 1.519875e7, pa = 101325.0;
  ParticleSimulation sim(
      scene_from(fmt::format(R"(
kind = "sph"
t_end = {:.17g}
[sph]
length = {:.17g}
spacing = {:.17g}
p_initial = {:.17g}
p_ambient = {:.17g}
[eos]
closure = "three_stage"
[integrator]
integrator = "dopri5"
rtol = 1e-6
)",
                             t_end, length, length / (quick ? 500 : 1000), p1, pa)));
  sim.run_quiet();
  const Sums sums = sim.sums();
  auto get = [&](const char* name) {
    for (const auto& [k, v] : sums)
      if (k == name) return v;
    return nan;
  };
  const double mass = get("mass"), momentum = get("momentum");
  const double impulses = get("wall_impulse") + get("ambient_impulse");
  return {match("seed scene", "mass-mean velocity at 10 us", "m/s", momentum / mass,
                (p1 - pa) * t_end / mass, 5e-3),
          Check{"seed scene", "momentum less impulses, relative", "",
                std::abs(momentum - impulses) / std::abs(impulses), 1e-12, 0.0, true,
                Check::Kind::below}};
}

std::vector<Check> wood_case(bool quick) {
  std::vector<Check> out;
  for (const WoodCase& c : wood_cases(quick))
    out.push_back(match("Wood speed", fmt::format("K0 = {:g}, 1 atm", c.K0), "m/s",
                        wood_midpoint_speed(c), wood_speed(c.K0), 2e-2));
  return out;
}

std::vector<Check> dispersion_case(bool quick) {
  const BubblyMedium medium;
  std::vector<Check> out;
  const double f0 = medium.omega0() / (2 * pi);
  for (double f : dispersion_frequencies(medium, quick)) {
    // In the band the full run waits out the onset's ringing (measure_dispersion).
    const bool band = medium.k_squared(2 * pi * f) < 0.0;
    const DispersionMeasurement m =
        measure_dispersion(medium, f, quick ? 20.0 : 40.0, band && !quick ? 32.0 : 0.0);
    const std::string at = fmt::format("f = {:.3f} MHz ({:.2f} f0)", f / 1e6, f / f0);
    if (m.k_squared_expected > 0) {
      out.push_back(match("dispersion", "phase speed, " + at, "m/s", m.phase_speed,
                          m.phase_speed_expected, 5e-2));
    } else {
      out.push_back(match("dispersion", "decay rate in the band, " + at, "1/m", m.decay_rate,
                          m.decay_expected, 0.1));
      out.push_back(Check{"dispersion",
                          fmt::format("amplitude ratio over {:.2f} mm, {}", 1e3 * m.depth_span, at),
                          "", m.amplitude_ratio, 0.2, 0.0, true, Check::Kind::below});
    }
  }
  return out;
}

}  // namespace

bool Check::pass() const {
  if (!std::isfinite(measured)) return false;
  switch (kind) {
    case Kind::below:
      return measured <= expected;
    case Kind::above:
      return measured >= expected;
    case Kind::match:
      break;
  }
  const double error = std::abs(measured - expected);
  return error <= (absolute ? tolerance : tolerance * std::abs(expected));
}

std::vector<Case> cases() {
  return {
      {"Rayleigh collapse", "Rayleigh 1917: t_c = 0.91468 R0 sqrt(rho/dp)", rayleigh_case},
      {"Minnaert", "Minnaert 1933; with surface tension Brennen 1995", minnaert_case},
      {"release fan (K0 = 0)", "exact simple wave of the Tait law (model.md §5)", release_case},
      {"seed scene", "the wall's impulse (p1 - pa) t (model.md §5, §7)", wall_case},
      {"Wood speed", "Wood 1930", wood_case},
      {"dispersion", "van Wijngaarden 1968; Commander & Prosperetti 1989, inviscid",
       dispersion_case},
  };
}

std::string table(const std::vector<Check>& checks) {
  std::string t = "| case | quantity | measured | expected | tolerance | result |\n";
  t += "| --- | --- | --- | --- | --- | --- |\n";
  for (const Check& c : checks) {
    const std::string unit = c.unit.empty() ? "" : " " + c.unit;
    std::string tol;
    if (c.kind == Check::Kind::below)
      tol = "at most";
    else if (c.kind == Check::Kind::above)
      tol = "at least";
    else
      tol = c.absolute ? fmt::format("{:g}{}", c.tolerance, unit)
                       : fmt::format("{:g}%", 100 * c.tolerance);
    t += fmt::format("| {} | {} | {:.6g}{} | {:.6g}{} | {} | {} |\n", c.case_name, c.quantity,
                     c.measured, unit, c.expected, unit, tol, c.pass() ? "pass" : "FAIL");
  }
  return t;
}

}  // namespace bubbly::validation
