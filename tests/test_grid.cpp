// The 1D Lagrangian grid (kind = "grid", docs/grid-solver.md), an independent solver of the
// seed layer's equations, against numbers from outside the code: the exact simple wave of the
// Tait law (physics/tait_simple_wave.hpp), the wall's impulse (p1 - pa) t (model.md §5), and
// the SPH solver of the same scene (verification.md, "independent solver").
#include <hdf5.h>

#include <catch2/catch.hpp>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <map>
#include <nlohmann/json.hpp>
#include <sstream>

#include "framework/errors.hpp"
#include "framework/grid_scene.hpp"
#include "physics/tait_simple_wave.hpp"
#include "support.hpp"

using namespace bubbly;
namespace fs = std::filesystem;

namespace {

constexpr double length = 0.05, p1 = 1.519875e7, pa = 101325.0;

/// The seed layer (model.md §5) on the grid; with closure = "three_stage" it carries the
/// seed's bubbles, integrated as the SPH helper test::seed_layer does (dopri5, rtol 1e-6).
std::string grid_layer(long cells, double t_end, const std::string& closure,
                       const std::string& extra = "") {
  return fmt::format(
      R"(
kind = "grid"
t_end = {:.17g}
[grid]
length = 0.05
cells = {}
p_initial = 1.519875e7
p_ambient = 101325.0
{}
[eos]
closure = "{}"
{}
)",
      t_end, cells, extra, closure,
      closure == "three_stage" ? "[integrator]\nintegrator = \"dopri5\"\nrtol = 1e-6" : "");
}

/// Piecewise-linear interpolation of (xs, ys), xs increasing, at x (held beyond the ends).
double interpolate(const std::vector<double>& xs, const std::vector<double>& ys, double x) {
  if (x <= xs.front()) return ys.front();
  if (x >= xs.back()) return ys.back();
  const auto k = static_cast<std::size_t>(std::upper_bound(xs.begin(), xs.end(), x) - xs.begin());
  const double s = (x - xs[k - 1]) / (xs[k] - xs[k - 1]);
  return ys[k - 1] + s * (ys[k] - ys[k - 1]);
}

/// One snapshot's fields, copied by name.
using Fields = std::map<std::string, std::vector<double>>;

/// Copies the named fields at every snapshot time.
struct SnapshotRecorder : Observer {
  SnapshotRecorder(const ParticleStore& s, std::vector<std::string> names)
      : store(s), fields(std::move(names)) {}
  void snapshot(double t) override {
    Fields f;
    for (const auto& name : fields) {
      const double* d = store.data(name);
      f[name].assign(d, d + store.size());
    }
    times.push_back(t);
    rows.push_back(std::move(f));
  }
  const ParticleStore& store;
  std::vector<std::string> fields;
  std::vector<double> times;
  std::vector<Fields> rows;
};

/// Node positions and velocities of the grid, the wall node (0, 0) first.
void grid_nodes(const Fields& g, std::vector<double>& x, std::vector<double>& v) {
  x.assign(1, 0.0);
  v.assign(1, 0.0);
  x.insert(x.end(), g.at("x_node").begin(), g.at("x_node").end());
  v.insert(v.end(), g.at("v_node").begin(), g.at("v_node").end());
}

}  // namespace

TEST_CASE("grid release fan: plateau, half-plateau point and convergence against the exact wave",
          "[grid][release]") {
  // The liquid alone (K0 = 0, Tait closure). The velocities compared are the nodes' own (the
  // staggered grid's unknowns), at their positions.
  const double t_end = 1e-5;
  const TaitRelease exact = TaitRelease::from(Tait::from(TaitParams{}), p1, pa);
  const double u_half = 0.5 * exact.u_out;
  const double exact_half = (exact.c1 - 3.0 * u_half - u_half) * t_end;  // c = c1 - 3 u (n = 7)
  REQUIRE(exact.u_out == Approx(9.933).margin(5e-4));                    // model.md §5
  std::vector<double> spacing, l1;
  for (long cells : {1000L, 2000L, 4000L}) {
    GridSimulation sim(test::scene_from(grid_layer(cells, t_end, "tait")));
    sim.run_quiet();
    REQUIRE(sim.scheduler().time() == t_end);
    const auto& x = sim.hydro().node_positions();
    const auto& u = sim.hydro().node_velocities();
    const double dx = length / static_cast<double>(cells);
    double err = 0.0, plateau = 0.0, half_point = 0.0;
    int plateau_n = 0;
    for (std::size_t j = 1; j < x.size(); ++j) {
      const double d = length - x[j];
      // Trapezoid weights: the end nodes stand for half a cell.
      err += std::abs(u[j] - tait_release_velocity(exact, d, t_end)) * dx *
             (j + 1 == x.size() ? 0.5 : 1.0);
      if (d > 0.002 && d < 0.008) plateau += u[j], ++plateau_n;
    }
    plateau /= plateau_n;
    for (std::size_t j = 1; j < x.size(); ++j)
      if (u[j] >= 0.5 * plateau) {
        const double s = (0.5 * plateau - u[j - 1]) / (u[j] - u[j - 1]);
        half_point = length - (x[j - 1] + s * (x[j] - x[j - 1]));
        break;
      }
    spacing.push_back(dx);
    l1.push_back(err);
    std::cout << fmt::format(
        "grid release, {} cells: plateau {:.5f} m/s, half point {:.4f} cm, "
        "L1(v) {:.4e} m^2/s\n",
        cells, plateau, 100 * half_point, err);
    CHECK(plateau == Approx(exact.u_out).epsilon(1e-3));
    CHECK(std::abs(half_point - exact_half) < 2 * dx);
  }
  const double order = test::fitted_order(spacing, l1);
  std::cout << fmt::format(
      "grid release: exact plateau {:.5f} m/s, half point {:.4f} cm; fitted "
      "order of the L1 error of v: {:.3f}\n",
      exact.u_out, 100 * exact_half, order);
  CHECK(order >= 0.5);
}

TEST_CASE("grid momentum: the wall's impulse, to round-off and against (p1 - pa) t",
          "[grid][momentum]") {
  // Until the wave reaches the wall (33 us) the wall cell stays at p1, so the layer gains
  // (p1 - pa) t per unit area (model.md §5: mass-mean velocity 3.00 m/s at 10 us), with or
  // without bubbles. Interior forces cancel in pairs: the momentum is the impulses' sum.
  const double t = 1e-5;
  for (const std::string closure : {"tait", "three_stage"}) {
    GridSimulation sim(test::scene_from(grid_layer(1000, t, closure)));
    sim.run_quiet();
    const Sums s = sim.sums();
    const double mass = test::sum_of(s, "mass"), momentum = test::sum_of(s, "momentum");
    const double exact = (p1 - pa) * t / mass;
    std::cout << fmt::format(
        "grid, {}: mass-mean velocity at 10 us {:.6f} m/s, (p1 - pa) t / M "
        "= {:.6f} m/s\n",
        closure, momentum / mass, exact);
    INFO(closure);
    CHECK(exact == Approx(3.00).margin(0.005));
    CHECK(momentum / mass == Approx(exact).epsilon(0.01));
    const double impulse = test::sum_of(s, "wall_impulse") + test::sum_of(s, "ambient_impulse");
    CHECK(std::abs(momentum - impulse) <= 1e-11 * test::sum_of(s, "wall_impulse"));
  }
}

namespace {

/// Total energy at every series time of the bubbly seed layer at 500 cells over 60 us.
std::vector<double> grid_energy(double cfl) {
  GridSimulation sim(
      test::scene_from(grid_layer(500, 6e-5, "three_stage"), {fmt::format("grid.cfl={}", cfl)}));
  std::vector<double> e;
  struct Watch : Observer {
    GridSimulation& sim;
    std::vector<double>& e;
    Watch(GridSimulation& s, std::vector<double>& out) : sim(s), e(out) {}
    void series(double) override { e.push_back(test::total_energy(sim.sums())); }
  } watch(sim, e);
  sim.run_quiet(&watch);
  return e;
}

/// The largest rise of the energy from one row to the next, relative to the initial energy.
double largest_rise(const std::vector<double>& e) {
  double worst = 0.0;
  for (std::size_t k = 1; k < e.size(); ++k) worst = std::max(worst, (e[k] - e[k - 1]) / e[0]);
  return worst;
}

}  // namespace

TEST_CASE("grid energy never grows: the artificial viscosity only dissipates", "[grid][energy]") {
  // verification.md: kinetic + liquid + gas + bubble kinetic energy, less the ambient
  // pressure's work, over the release and the reflection from the wall (60 us). The
  // semi-discrete grid conserves it exactly but for q; what the time integrator adds is
  // truncation error, which must fall with the step.
  const std::vector<double> e = grid_energy(0.4), fine = grid_energy(0.2);
  const double rise = largest_rise(e), rise_fine = largest_rise(fine);
  std::cout << fmt::format(
      "grid energy {:.6e} -> {:.6e} J/m^2 over 60 us; largest rise between "
      "rows {:.2e} of E0 at cfl 0.4, {:.2e} at cfl 0.2\n",
      e.front(), e.back(), rise, rise_fine);
  CHECK(e.back() < e.front());
  CHECK(rise < 1e-5);
  CHECK(rise_fine < rise / 3.0);
}

namespace {

/// v, p and R of every cell after a short run at Courant number `cfl`.
std::vector<double> ringing_state(const std::string& splitting, double cfl) {
  // A layer at rest at 1 atm whose bubbles start ringing (R' = 1 m/s): smooth in time, as the
  // SPH splitting test (test_coupled) has it; a release starts with a jump.
  GridSimulation sim(test::scene_from(
      grid_layer(250, 1.5e-6, "three_stage", fmt::format("splitting = \"{}\"", splitting)),
      {fmt::format("grid.cfl={}", cfl), "integrator.rtol=1e-11", "dt_out=1.5e-6",
       "grid.p_initial=101325.0", "bubble.Rdot0=1.0"}));
  sim.run_quiet();
  return test::concatenated_fields(sim.store(), {"v", "p", "R"});
}

}  // namespace

TEST_CASE("grid time order: Lie first, Strang with drift-kick-drift second", "[grid][order]") {
  for (const std::string splitting : {"lie", "strang"}) {
    const auto ref = ringing_state(splitting, 0.4 / 32);
    std::vector<double> dts, errs;
    for (double cfl : {0.4, 0.2, 0.1}) {
      dts.push_back(cfl);
      errs.push_back(test::relative_difference(ringing_state(splitting, cfl), ref));
    }
    const double order = test::fitted_order(dts, errs);
    std::cout << fmt::format(
        "grid, {} splitting: errors {:.3e} {:.3e} {:.3e}, observed order "
        "{:.2f}\n",
        splitting, errs[0], errs[1], errs[2], order);
    INFO(splitting);
    if (splitting == "lie") {
      CHECK(order > 0.8);
      CHECK(order < 1.4);
    } else {
      CHECK(order > 1.7);
    }
  }
}

namespace {

/// L1 differences between the SPH and the grid solution of the seed scene at 10, 20 and
/// 30 us, relative to the pressure jump (p) and to the plateau velocity 11.28 m/s (v).
struct Difference {
  double t, p, v;
};

std::vector<Difference> sph_grid_difference(long n) {
  const std::string times = "times = [1e-5, 2e-5, 3e-5]\n";
  ParticleSimulation sph(test::scene_from(
      times + test::seed_layer(length / static_cast<double>(n), 3e-5, "three_stage")));
  SnapshotRecorder s(sph.store(), {"x", "v", "p", "m", "rho"});
  sph.run_quiet(-1, &s);
  GridSimulation grid(test::scene_from(times + grid_layer(n, 3e-5, "three_stage")));
  SnapshotRecorder g(grid.store(), {"x", "p", "x_node", "v_node"});
  grid.run_quiet(&g);
  REQUIRE(s.rows.size() == 3);
  REQUIRE(g.rows.size() == 3);
  const double v_plateau = 11.28;  // the equilibrium simple wave (model.md §5; test_coupled)
  std::vector<Difference> out;
  for (std::size_t k = 0; k < 3; ++k) {
    const Fields& a = s.rows[k];
    const Fields& b = g.rows[k];
    std::vector<double> xn, vn;
    grid_nodes(b, xn, vn);
    // The grid interpolated onto the SPH particles (Eulerian positions): p through the cell
    // centres, v through the nodes; each particle weighted by its volume m/rho. The first mm
    // at the free boundary is left out (verification.md).
    double dp = 0.0, dv = 0.0, volume = 0.0;
    for (std::size_t i = 0; i < a.at("x").size(); ++i) {
      const double x = a.at("x")[i];
      if (x > length - 1e-3) continue;
      const double w = a.at("m")[i] / a.at("rho")[i];
      dp += w * std::abs(a.at("p")[i] - interpolate(b.at("x"), b.at("p"), x));
      dv += w * std::abs(a.at("v")[i] - interpolate(xn, vn, x));
      volume += w;
    }
    out.push_back({s.times[k], dp / volume / (p1 - pa), dv / volume / v_plateau});
  }
  return out;
}

}  // namespace

TEST_CASE("SPH and grid agree on the seed scene up to 30 us and converge toward each other",
          "[grid][sph][independent]") {
  // verification.md: within 2% (L1, relative to the jump and to the plateau velocity) at the
  // default resolution, L/1000 (cases/decompression_1d.toml), closer as both are refined.
  // L/2000 is as far as a test should go on this machine; scripts/compare_grid_sph.py takes
  // the comparison to L/4000 (docs/grid-solver.md).
  const std::vector<long> resolutions = {500, 1000, 2000};
  std::vector<std::vector<Difference>> d;
  for (long n : resolutions) {
    d.push_back(sph_grid_difference(n));
    for (const Difference& e : d.back())
      std::cout << fmt::format(
          "L/{} at {:.0f} us: L1(p) {:.3f}% of p1 - pa, L1(v) {:.3f}% of "
          "11.28 m/s\n",
          n, 1e6 * e.t, 100 * e.p, 100 * e.v);
  }
  std::vector<double> h;
  for (long n : resolutions) h.push_back(1.0 / static_cast<double>(n));
  for (std::size_t k = 0; k < 3; ++k) {
    std::vector<double> ep, ev;
    for (const auto& row : d) ep.push_back(row[k].p), ev.push_back(row[k].v);
    const double order_p = test::fitted_order(h, ep), order_v = test::fitted_order(h, ev);
    std::cout << fmt::format(
        "at {:.0f} us: observed order of the SPH-grid difference: p {:.2f}, "
        "v {:.2f}\n",
        1e6 * d[0][k].t, order_p, order_v);
    INFO("snapshot " << k);
    CHECK(d[1][k].p < 0.02);  // L/1000, the default
    CHECK(d[1][k].v < 0.02);
    for (std::size_t r = 1; r < d.size(); ++r) {
      CHECK(d[r][k].p < 0.95 * d[r - 1][k].p);
      CHECK(d[r][k].v < 0.95 * d[r - 1][k].v);
    }
    CHECK(order_p > 0.2);
    CHECK(order_v > 0.2);
  }
}

TEST_CASE("a grid scene: its keys, and the output folder of an SPH run", "[grid][scene]") {
  // Keys of SPH-only modules are refused, and so are closures the grid does not have.
  const std::string base = grid_layer(100, 1e-6, "three_stage");
  CHECK_THROWS_AS(test::scene_from(base + "\n[sph]\nspacing = 5e-4\n"), SceneError);
  CHECK_THROWS_AS(test::scene_from(base, {"bubble.stage3_law=linear"}), SceneError);
  CHECK_THROWS_AS(GridSimulation(test::scene_from(grid_layer(100, 1e-6, "cutoff"))), SceneError);
  CHECK_THROWS_AS(test::scene_from(grid_layer(1, 1e-6, "tait")), SceneError);
  // A liquid grid has no bubble fields.
  GridSimulation liquid(test::scene_from(grid_layer(100, 1e-6, "tait")));
  for (const char* f : {"R", "Rdot", "K", "stage", "p_gas"}) CHECK_FALSE(liquid.store().has(f));

  const fs::path dir = fs::temp_directory_path() / "bubbly-grid-output-test";
  fs::remove_all(dir);
  GridSimulation sim(
      test::scene_from("times = [0.0, 1e-6]\ndt_out = 1e-7\n" +
                       grid_layer(100, 1e-6, "three_stage", "probes = [0, 99, 0.025]")));
  const RunSummary r = sim.run(dir.string(), false);
  REQUIRE(r.status == "ok");
  for (const char* f : {"snapshots.h5", "snapshots.xdmf", "probes.csv", "summary.json",
                        "scene.toml", "stages.csv", "snapshots/000000.h5", "snapshots/000001.h5"})
    CHECK(fs::exists(dir / f));
  std::ifstream in(dir / "summary.json");
  const auto j = nlohmann::json::parse(in);
  CHECK(j["status"] == "ok");
  CHECK(j["particles"] == 100);
  hid_t file = H5Fopen((dir / "snapshots.h5").c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
  REQUIRE(file >= 0);
  for (const char* f :
       {"x", "v", "p", "rho", "m", "K", "R", "Rdot", "p_gas", "stage", "q", "x_node", "v_node"}) {
    INFO(f);
    CHECK(H5Lexists(file, (std::string("/snapshots/000001/") + f).c_str(), H5P_DEFAULT) > 0);
  }
  H5Fclose(file);
  std::ifstream probes(dir / "probes.csv");
  std::string header;
  std::getline(probes, header);
  for (const char* column :
       {"momentum", "wall_impulse", "E_kinetic", "E_gas", "p_0", "p_99", "p_50", "R_50"}) {
    INFO(column);
    CHECK(header.find(column) != std::string::npos);
  }
  fs::remove_all(dir);
}
