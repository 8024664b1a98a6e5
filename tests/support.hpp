#pragma once
// Helpers shared by the tests: scenes from text, the seed layer, a recording observer.
#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <exception>
#include <functional>
#include <string>
#include <thread>
#include <vector>

#include "framework/particle_simulation.hpp"
#include "framework/registry.hpp"

namespace bubbly::test {

inline Scene scene_from(const std::string& text, const std::vector<std::string>& overrides = {}) {
  const Registry registry = builtin_registry();
  return Scene::parse(text, "test.toml", overrides, registry.modules());
}

/// The seed layer (model.md §5): 5 cm of water at 150 atm, wall at x = 0, released to 1 atm at
/// x = 5 cm; with `closure = "three_stage"` it carries the seed's bubbles (the [bubble] defaults:
/// K0 = 1e-4, R0 = 5 um, gamma = 1.4) integrated by dopri5 at rtol 1e-6.
inline std::string seed_layer(double spacing, double t_end, const std::string& closure,
                              const std::string& extra = "") {
  return fmt::format(
      R"(
kind = "sph"
t_end = {:.17g}
[sph]
length = 0.05
spacing = {:.17g}
p_initial = 1.519875e7
p_ambient = 101325.0
{}
[eos]
closure = "{}"
{}
)",
      t_end, spacing, extra, closure,
      closure == "three_stage" ? "[integrator]\nintegrator = \"dopri5\"\nrtol = 1e-6" : "");
}

/// The seed layer without bubbles (K0 = 0).
inline std::string seed_liquid_layer(double spacing, double t_end, const std::string& extra = "") {
  return seed_layer(spacing, t_end, "tait", extra);
}

/// The named fields of every particle, one after the other (f0 of all, then f1, ...).
inline std::vector<double> concatenated_fields(const ParticleStore& store,
                                               const std::vector<std::string>& names) {
  std::vector<double> out;
  for (const auto& name : names) {
    const double* d = store.data(name);
    out.insert(out.end(), d, d + store.size());
  }
  return out;
}

/// For `fields` fields concatenated as above: max |f - f_ref| / max |f_ref| over the
/// particles of each, the largest of them.
inline double relative_difference(const std::vector<double>& a, const std::vector<double>& ref,
                                  std::size_t fields = 3) {
  const std::size_t n = ref.size() / fields;
  double worst = 0.0;
  for (std::size_t f = 0; f < fields; ++f) {
    double diff = 0.0, scale = 0.0;
    for (std::size_t i = f * n; i < (f + 1) * n; ++i) {
      diff = std::max(diff, std::abs(a[i] - ref[i]));
      scale = std::max(scale, std::abs(ref[i]));
    }
    worst = std::max(worst, diff / scale);
  }
  return worst;
}

/// The named global sum, NaN if absent.
inline double sum_of(const Sums& sums, const std::string& name) {
  for (const auto& [k, v] : sums)
    if (k == name) return v;
  return 0.0 / 0.0;
}

/// Kinetic + internal energy of every module, less the work the ambient pressure did.
inline double total_energy(const Sums& sums) {
  double e = 0.0;
  for (const auto& [k, v] : sums)
    if (k.rfind("E_", 0) == 0) e += v;
  return e - sum_of(sums, "W_ambient");
}

/// Records the global sums at every series time.
struct SumsRecorder : Observer {
  explicit SumsRecorder(const ParticleSimulation& s) : sim(s) {}
  void series(double t) override {
    times.push_back(t);
    rows.push_back(sim.sums());
  }
  double value(std::size_t row, const std::string& name) const { return sum_of(rows[row], name); }
  double energy(std::size_t row) const { return total_energy(rows[row]); }
  const ParticleSimulation& sim;
  std::vector<double> times;
  std::vector<Sums> rows;
};

/// Least-squares slope of log(err) against log(h).
inline double fitted_order(const std::vector<double>& h, const std::vector<double>& err) {
  double sx = 0, sy = 0, sxx = 0, sxy = 0;
  const double n = static_cast<double>(h.size());
  for (std::size_t i = 0; i < h.size(); ++i) {
    const double x = std::log(h[i]), y = std::log(err[i]);
    sx += x, sy += y, sxx += x * x, sxy += x * y;
  }
  return (n * sxy - sx * sy) / (n * sxx - sx * sx);
}

/// The scene key that moves the initial pressure p_initial by `ulps` ulps (up where positive):
/// the disturbance by which the tests measure what round-off makes of a run.
inline std::string ulps_away(int ulps, double p_initial) {
  double p = p_initial;
  for (int k = 0; k < std::abs(ulps); ++k) p = std::nextafter(p, ulps > 0 ? 2.0 * p_initial : 0.0);
  return fmt::format("sph.p_initial={:.17g}", p);
}

/// Runs the jobs on threads of their own, `beside` on the calling thread meanwhile, and
/// rethrows the first exception any of them threw once all have ended (an exception on a
/// thread would otherwise end the test binary, not fail the test).
inline void run_on_threads(const std::vector<std::function<void()>>& jobs,
                           const std::function<void()>& beside = {}) {
  std::vector<std::exception_ptr> errors(jobs.size() + 1);
  std::vector<std::thread> threads;
  for (std::size_t k = 0; k < jobs.size(); ++k)
    threads.emplace_back([&, k] {
      try {
        jobs[k]();
      } catch (...) {
        errors[k] = std::current_exception();
      }
    });
  try {
    if (beside) beside();
  } catch (...) {
    errors.back() = std::current_exception();
  }
  for (auto& t : threads) t.join();
  for (const auto& e : errors)
    if (e) std::rethrow_exception(e);
}

}  // namespace bubbly::test
