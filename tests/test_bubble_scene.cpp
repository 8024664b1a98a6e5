// 0D bubble scenes (kind = "bubble") through the scene file, the registry and the output folder,
// against closed forms and an independent integrator:
//   - cases/rayleigh_collapse.toml: time of the minimum radius against Rayleigh's
//     t_c = 0.91468 R0 sqrt(rho/dp) (Lord Rayleigh, Phil. Mag. 34 (1917) 94), within 0.2%;
//   - cases/minnaert.toml: the period of small oscillations against Minnaert's frequency
//     (M. Minnaert, Phil. Mag. 16 (1933) 235) and, with surface tension, against
//     omega0^2 = [3 gamma (p0 + 2 sigma/R0) - 2 sigma/R0] / (rho R0^2) (C. E. Brennen,
//     Cavitation and Bubble Dynamics, 1995, ch. 4), within 0.2%;
//   - cases/driven_keller_miksis.toml: the response curve R_max(f) from dopri5 against SUNDIALS
//     CVODE (BDF, an independent method and code) at tight tolerance, to 1e-6 relative;
//   - bad 0D scenes refused with exit code 2 naming the key, a failed bubble giving exit code 3
//     and status "failed" (design.md, "The user-facing contract").
#include <sys/wait.h>

#include <catch2/catch.hpp>

#include "command.hpp"
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <vector>

#include "framework/bubble_scene.hpp"
#include "framework/errors.hpp"
#include "framework/integrator_keys.hpp"
#include "framework/registry.hpp"

using namespace bubbly;
namespace fs = std::filesystem;

namespace {

constexpr double pi = 3.14159265358979323846;

std::string case_file(const std::string& name) {
  return std::string(BUBBLY_SOURCE_DIR) + "/cases/" + name;
}

fs::path fresh_dir(const std::string& name) {
  const fs::path dir = fs::temp_directory_path() / ("bubbly-bubble-scene-" + name);
  fs::remove_all(dir);
  return dir;
}

std::string read_text(const fs::path& path) {
  std::ifstream in(path);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

/// A CSV file with a header row: its column names and its numeric columns (a column that is
/// not numeric, e.g. a status, is read as NaN).
struct Table {
  std::vector<std::string> names;
  std::map<std::string, std::vector<double>> columns;
  std::vector<std::vector<std::string>> text;  // the raw cells, row by row
  const std::vector<double>& operator[](const std::string& name) const { return columns.at(name); }
  std::size_t rows() const { return text.size(); }
};

std::vector<std::string> split(const std::string& line) {
  std::vector<std::string> out;
  std::stringstream s(line);
  std::string cell;
  while (std::getline(s, cell, ',')) out.push_back(cell);
  return out;
}

Table read_csv(const fs::path& path) {
  Table t;
  std::ifstream in(path);
  std::string line;
  REQUIRE(std::getline(in, line));
  t.names = split(line);
  while (std::getline(in, line)) {
    const auto cells = split(line);
    REQUIRE(cells.size() == t.names.size());
    t.text.push_back(cells);
    for (std::size_t c = 0; c < cells.size(); ++c) {
      char* end = nullptr;
      const double v = std::strtod(cells[c].c_str(), &end);
      t.columns[t.names[c]].push_back(end && *end == '\0' ? v : NAN);
    }
  }
  return t;
}

using test::CommandResult;
using test::run_bubbly;

/// Runs a scene file through the registry into `dir`, as `bubbly run` does.
RunSummary run_scene(const std::string& file, const fs::path& dir,
                     const std::vector<std::string>& overrides = {}) {
  const Registry registry = builtin_registry();
  const Scene scene = registry.load(file, overrides);
  const auto sim = registry.build(scene, Log(Log::Level::warning));
  return sim->run(dir.string(), false);
}

/// Times of the maxima of R in a series of (t, R, R'): where R' turns from positive to
/// non-positive, the root of the derivative of the cubic Hermite interpolant of R.
std::vector<double> maxima_times(const Table& s) {
  const auto &t = s["t"], &R = s["R"], &v = s["Rdot"];
  std::vector<double> out;
  for (std::size_t k = 1; k < t.size(); ++k) {
    if (!(v[k - 1] > 0 && v[k] <= 0)) continue;
    const double h = t[k] - t[k - 1];
    // p(s) = a s^3 + b s^2 + c s + d on [0, 1] with p(0) = R0, p(1) = R1, p'(0) = h v0,
    // p'(1) = h v1; the maximum is the root of 3 a s^2 + 2 b s + c in (0, 1).
    const double d0 = h * v[k - 1], d1 = h * v[k];
    const double a = 2 * (R[k - 1] - R[k]) + d0 + d1;
    const double b = 3 * (R[k] - R[k - 1]) - 2 * d0 - d1;
    const double c = d0;
    double s_root;
    if (std::fabs(a) < 1e-300) {
      s_root = -c / (2 * b);
    } else {
      const double disc = std::sqrt(std::fmax(b * b - 3 * a * c, 0.0));
      const double r1 = (-b + disc) / (3 * a), r2 = (-b - disc) / (3 * a);
      s_root = (r1 >= 0 && r1 <= 1) ? r1 : r2;
    }
    out.push_back(t[k - 1] + s_root * h);
  }
  return out;
}

double mean_period(const std::vector<double>& maxima) {
  REQUIRE(maxima.size() >= 3);
  return (maxima.back() - maxima.front()) / static_cast<double>(maxima.size() - 1);
}

void write_text(const fs::path& path, const std::string& text) {
  std::ofstream out(path);
  out << text;
}

}  // namespace

TEST_CASE("Rayleigh collapse case: minimum radius at 0.91468 R0 sqrt(rho/dp) within 0.2%",
          "[bubble_scene][rayleigh]") {
  const fs::path dir = fresh_dir("rayleigh");
  const RunSummary r = run_scene(case_file("rayleigh_collapse.toml"), dir);
  REQUIRE(r.status == "ok");

  const Table s = read_csv(dir / "bubble.csv");
  CHECK(s.names == std::vector<std::string>{"t", "R", "Rdot", "p_gas"});
  // The scene's own numbers: R0 = 1 mm, rho = 1000 kg/m^3, dp = p_inf - p_gas0 = 1e5 - 1 Pa.
  const double R0 = 1e-3, rho = 1000.0, dp = 1e5 - 1.0;
  const double t_c = 0.91468 * R0 * std::sqrt(rho / dp);  // Rayleigh (1917)
  std::size_t k_min = 0;
  for (std::size_t k = 0; k < s.rows(); ++k)
    if (s["R"][k] < s["R"][k_min]) k_min = k;
  const double t_min = s["t"][k_min];
  std::printf("Rayleigh collapse case: t_min = %.6e s, t_min/t_c - 1 = %.3e (dt_out/t_c = %.1e)\n",
              t_min, t_min / t_c - 1, (s["t"][1] - s["t"][0]) / t_c);
  CHECK(std::fabs(t_min / t_c - 1) < 2e-3);
  // The wall moves inwards before the minimum and outwards after it.
  CHECK(s["Rdot"][k_min - 1] < 0);
  CHECK(s["Rdot"][k_min + 1] > 0);
  // Rayleigh's equation conserves energy: with no damping the rebound returns close to R0 at
  // about 2 t_c (the gas of 1e-5 dp stores a little of it).
  double R_rebound = 0;
  for (std::size_t k = k_min; k < s.rows(); ++k) R_rebound = std::fmax(R_rebound, s["R"][k]);
  CHECK(R_rebound > 0.99 * R0);
  CHECK(R_rebound <= R0 * (1 + 1e-6));
  // p_gas is the polytropic law at the sampled radius.
  CHECK(s["p_gas"][k_min] == Approx(1.0 * std::pow(R0 / s["R"][k_min], 4.2)).epsilon(1e-9));
}

TEST_CASE("Minnaert case: frequency within 0.2%, with and without surface tension",
          "[bubble_scene][minnaert]") {
  const double R0 = 10e-6, rho = 1000.0, p0 = 101325.0, gamma = 1.4;
  for (double sigma : {0.0, 0.0728}) {
    const fs::path dir = fresh_dir(sigma > 0 ? "minnaert-sigma" : "minnaert");
    const RunSummary r =
        run_scene(case_file("minnaert.toml"), dir, {"bubble.sigma=" + std::to_string(sigma)});
    REQUIRE(r.status == "ok");
    const double T = mean_period(maxima_times(read_csv(dir / "bubble.csv")));
    // Minnaert (1933); with surface tension Brennen (1995) ch. 4.
    const double omega0 =
        std::sqrt((3 * gamma * (p0 + 2 * sigma / R0) - 2 * sigma / R0) / (rho * R0 * R0));
    const double f = 1 / T, f0 = omega0 / (2 * pi);
    std::printf("Minnaert case, sigma = %g: f = %.6e Hz, f/f0 - 1 = %.3e\n", sigma, f, f / f0 - 1);
    CHECK(std::fabs(f / f0 - 1) < 2e-3);
    if (sigma > 0) {
      // Surface tension raises the frequency by 5%: the test tells the two formulas apart.
      const double f_plain = std::sqrt(3 * gamma * p0 / rho) / (2 * pi * R0);
      CHECK(f / f_plain - 1 > 0.04);
    }
  }
}

TEST_CASE(
    "driven Keller-Miksis sweep: dopri5 and cvode agree on R_max to 1e-6 at every "
    "frequency",
    "[bubble_scene][keller_miksis]") {
  // The case as given (dopri5, rtol 1e-10) against CVODE at rtol 1e-13: CVODE's global error
  // falls only as rtol^0.7 (solvers/README.md), and the most sensitive frequency (156 kHz,
  // where the run ends in irregular, growing oscillations) needs 1e-13 to come within 1e-6.
  const fs::path dir_dp = fresh_dir("sweep-dopri5"), dir_cv = fresh_dir("sweep-cvode");
  const RunSummary r_dp = run_scene(case_file("driven_keller_miksis.toml"), dir_dp);
  const RunSummary r_cv = run_scene(case_file("driven_keller_miksis.toml"), dir_cv,
                                    {"integrator.integrator=cvode", "integrator.rtol=1e-13"});
  REQUIRE(r_dp.status == "ok");
  REQUIRE(r_cv.status == "ok");
  const Table a = read_csv(dir_dp / "sweep.csv"), b = read_csv(dir_cv / "sweep.csv");
  CHECK(a.names ==
        std::vector<std::string>{"frequency", "R_max", "R_max_over_R0", "t_R_max", "status"});
  REQUIRE(a.rows() == 60);
  REQUIRE(b.rows() == 60);
  CHECK(a["frequency"].front() == 2e4);
  CHECK(a["frequency"].back() == 1e6);
  double worst = 0, f_worst = 0;
  for (std::size_t k = 0; k < a.rows(); ++k) {
    CHECK(a.text[k][4] == "ok");
    CHECK(a["frequency"][k] == b["frequency"][k]);
    CHECK(a["R_max_over_R0"][k] == Approx(a["R_max"][k] / 10e-6).epsilon(1e-11));
    const double e = std::fabs(a["R_max"][k] / b["R_max"][k] - 1);
    if (e > worst) worst = e, f_worst = a["frequency"][k];
  }
  std::printf(
      "driven Keller-Miksis sweep: dopri5 (rtol 1e-10, %.2f s) vs cvode (rtol 1e-13, "
      "%.2f s): largest relative difference in R_max %.2e at %.4g Hz\n",
      r_dp.wall_seconds, r_cv.wall_seconds, worst, f_worst);
  CHECK(worst < 1e-6);

  const auto j = nlohmann::json::parse(read_text(dir_dp / "summary.json"));
  CHECK(j["status"] == "ok");
  CHECK(j["particles"] == 60);
  CHECK(j["integrator"] == "dopri5");
  CHECK(j["steps"].get<long>() == r_dp.steps);
  CHECK(j["ode"]["steps"].get<long>() == r_dp.steps);
  CHECK(j["ode"]["rhs_evals"].get<long>() > 6 * r_dp.steps);
  CHECK(j["sweep"]["window_start"].get<double>() == Approx(5e-5));
}

TEST_CASE("a ramp of the far-field pressure compresses the bubble to the gas law's radius",
          "[bubble_scene][ramp]") {
  // Rayleigh-Plesset with viscosity, in equilibrium at 1 bar, the far field ramped to 10 bar
  // between 10 and 110 us (33 natural periods: nearly quasi-static), then left to ring down
  // (viscous decay time rho R^2/(2 mu) = 17 us at the new radius). At rest under p_f the wall
  // pressure is the polytropic gas's, so R = R0 (p_g0/p_f)^(1/(3 gamma)) (physics/
  // polytropic_gas.hpp: a fixed mass of gas, p R^(3 gamma) constant).
  const Registry registry = builtin_registry();
  const Scene scene = Scene::parse(R"(
kind = "bubble"
t_end = 4e-4
dt_out = 1e-6
[bubble]
law = "rayleigh_plesset"
R0 = 10e-6
p_inf = 1e5
p_step = 9e5
t_step = 1e-5
ramp_time = 1e-4
mu = 1e-3
[integrator]
rtol = 1e-10
)",
                                   "ramp.toml", {}, registry.modules());
  const BubbleSimulation sim(scene);
  const BubbleResult r = sim.solve();
  REQUIRE(r.ok());
  REQUIRE(r.samples.size() == 401);
  double before = 0;
  for (const BubbleSample& s : r.samples)
    if (s.t <= 1e-5) before = std::fmax(before, std::fabs(s.R / 10e-6 - 1));
  CHECK(before < 1e-12);  // held at equilibrium until the ramp starts
  const double R_eq = 10e-6 * std::pow(1e5 / 1e6, 1 / (3 * 1.4));
  const BubbleSample& last = r.samples.back();
  std::printf("pressure ramp 1 -> 10 bar: R(t_end)/R_eq - 1 = %.3e\n", last.R / R_eq - 1);
  CHECK(last.R == Approx(R_eq).epsilon(1e-6));
  CHECK(last.p_gas == Approx(1e6).epsilon(1e-5));
}

TEST_CASE("a bubble scene's output folder and its resolved scene.toml", "[bubble_scene]") {
  const fs::path dir = fresh_dir("output");
  const RunSummary r = run_scene(case_file("minnaert.toml"), dir, {"t_end=1e-6"});
  REQUIRE(r.status == "ok");
  for (const char* f : {"bubble.csv", "summary.json", "scene.toml"}) CHECK(fs::exists(dir / f));
  CHECK_FALSE(fs::exists(dir / "sweep.csv"));
  const auto j = nlohmann::json::parse(read_text(dir / "summary.json"));
  for (const char* key : {"scene", "status", "particles", "steps", "t_end", "wall_seconds",
                          "particle_steps_per_second"})
    CHECK(j.contains(key));
  CHECK(j["scene"] == "minnaert");
  CHECK(j["particles"] == 1);
  CHECK(j["t_end"] == 1e-6);
  // dt_out = 1e-8 over 1 us: 100 intervals, 101 rows.
  CHECK(read_csv(dir / "bubble.csv").rows() == 101);
  // The resolved scene runs again to the same numbers.
  const fs::path again = fresh_dir("output-again");
  REQUIRE(run_scene((dir / "scene.toml").string(), again).status == "ok");
  CHECK(read_text(again / "bubble.csv") == read_text(dir / "bubble.csv"));
}

TEST_CASE("integrator keys: defaults, atol per component, checks against the method",
          "[bubble_scene][integrator]") {
  const Registry registry = builtin_registry();
  auto parse = [&](const std::string& extra, const std::vector<std::string>& set = {}) {
    return Scene::parse(
        "kind = \"bubble\"\nt_end = 1e-6\n[bubble]\nlaw = \"rayleigh\"\nR0 = 1e-5\n" + extra,
        "test.toml", set, registry.modules());
  };
  const Scene s = parse("");
  CHECK(integrator_from_scene(s) == ode::Method::dopri5);
  const double scale[2] = {1e-5, 1.0};
  const auto tol = tolerances_from_scene<2>(s, scale);
  CHECK(tol.rtol == 1e-8);
  CHECK(tol.atol[0] == Approx(1e-13));
  CHECK(tol.atol[1] == Approx(1e-8));
  const auto given = tolerances_from_scene<2>(parse("[integrator]\natol = [1e-14, 1e-7]\n"));
  CHECK(given.atol[0] == 1e-14);
  CHECK(given.atol[1] == 1e-7);
  // Without scales an empty atol cannot be resolved; a wrong count is refused.
  CHECK_THROWS_AS(tolerances_from_scene<2>(s), SceneError);
  CHECK_THROWS_AS(tolerances_from_scene<2>(parse("[integrator]\natol = [1e-14]\n")), SceneError);
  CHECK(step_control_from_scene(
            parse("", {"integrator.integrator=rk4", "integrator.fixed_step=1e-9"}))
            .fixed_step == 1e-9);
  CHECK_THROWS_AS(step_control_from_scene(parse("", {"integrator.integrator=rk4"})), SceneError);
  CHECK_THROWS_AS(step_control_from_scene(
                      parse("", {"integrator.integrator=cvode", "integrator.fixed_step=1e-9"})),
                  SceneError);
  // The table exists only in scenes with bubbles.
  CHECK_THROWS_AS(Scene::parse("kind = \"sph\"\nt_end = 1e-6\n[sph]\nlength = 0.01\nspacing = "
                               "1e-4\np_initial = 1e5\n[integrator]\nrtol = 1e-6\n",
                               "test.toml", {}, registry.modules()),
                  SceneError);
  // p_gas0 left out: equilibrium with p_inf, sigma and p_v (physics/bubble_wall.hpp).
  const auto eq = BubbleSettings::from_scene(
      parse("", {"bubble.law=rayleigh_plesset", "bubble.sigma=0.07", "bubble.p_v=2000"}));
  CHECK(eq.p_gas0 == Approx(101325.0 + 2 * 0.07 / 1e-5 - 2000));
}

TEST_CASE("bad 0D scenes are refused with exit code 2 naming the key", "[bubble_scene][scene]") {
  const fs::path dir = fresh_dir("bad");
  fs::create_directories(dir);
  struct Bad {
    const char* name;
    std::string body;
    const char* key;
    const char* what;
  };
  const std::string head = "kind = \"bubble\"\nt_end = 1e-6\n[bubble]\nR0 = 1e-5\n";
  const Bad cases[] = {
      {"c_l_with_rayleigh.toml", head + "law = \"rayleigh\"\nc_l = 1500.0\n", "bubble.c_l",
       "active only when"},
      {"sigma_with_rayleigh.toml", head + "law = \"rayleigh\"\nsigma = 0.07\n", "bubble.sigma",
       "active only when"},
      {"no_law.toml", head, "bubble.law", "missing required key"},
      {"atol_count.toml", head + "law = \"rayleigh\"\n[integrator]\natol = [1e-12, 1e-6, 1e-6]\n",
       "integrator.atol", "expected 2 entries"},
      {"rk4_no_step.toml", head + "law = \"rayleigh\"\n[integrator]\nintegrator = \"rk4\"\n",
       "integrator.fixed_step", "fixed steps"},
      {"window_too_long.toml",
       head + "law = \"rayleigh\"\np_amplitude = 1e4\nfrequency = [1e5, 2e5]\n"
              "window_periods = 1000\n",
       "bubble.window_periods", "longer than t_end"},
      {"amplitude_no_frequency.toml", head + "law = \"rayleigh\"\np_amplitude = 1e4\n",
       "bubble.frequency", "frequency > 0"},
  };
  for (const Bad& b : cases) {
    write_text(dir / b.name, b.body);
    const CommandResult r =
        run_bubbly("run " + (dir / b.name).string() + " -q -o " + (dir / "out").string());
    INFO(b.name << ": " << r.output);
    CHECK(r.code == exit_bad_scene);
    CHECK(r.output.find(b.name) != std::string::npos);
    CHECK(r.output.find(std::string("'") + b.key + "'") != std::string::npos);
    CHECK(r.output.find(b.what) != std::string::npos);
  }
  CHECK_FALSE(fs::exists(dir / "out" / "summary.json"));
}

TEST_CASE("a failed bubble ends the run with exit code 3 and status failed",
          "[bubble_scene][failure]") {
  // An empty cavity (p_gas0 = 0) collapses to R = 0 at Rayleigh's t_c = 0.91468 R0
  // sqrt(rho/dp) = 91.468 us (Rayleigh 1917), where its wall speed diverges: the integrator
  // must flag it there, not before.
  const fs::path dir = fresh_dir("failed");
  const CommandResult r = run_bubbly("run " + case_file("rayleigh_collapse.toml") + " -q -o " +
                                     dir.string() + " --set bubble.p_gas0=0");
  INFO(r.output);
  CHECK(r.code == exit_run_failed);
  CHECK(r.output.find("particle 0") != std::string::npos);
  const auto j = nlohmann::json::parse(read_text(dir / "summary.json"));
  CHECK(j["status"] == "failed");
  CHECK(j["failure"]["particle"] == 0);
  CHECK(j["failure"]["quantity"] == "R");
  CHECK_FALSE(j["failure"]["reason"].get<std::string>().empty());
  const double t_c = 0.91468 * 1e-3 * std::sqrt(1000.0 / 1e5);
  CHECK(j["failure"]["time"].get<double>() == Approx(t_c).epsilon(1e-3));
  CHECK(j["t_reached"].get<double>() == j["failure"]["time"].get<double>());
  // The series up to the failure stays readable.
  const Table s = read_csv(dir / "bubble.csv");
  CHECK(s.rows() > 9000);
  CHECK(s["t"].back() < t_c);
}
