// The output folder of design.md: files, layout, and a run repeated from its resolved
// scene.toml giving the same answer.
#include <hdf5.h>

#include <catch2/catch.hpp>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>

#include "framework/scheduler.hpp"
#include "support.hpp"

using namespace bubbly;
namespace fs = std::filesystem;

namespace {

std::string read_file(const fs::path& path) {
  std::ifstream in(path);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

const char* scene_text = R"(
name = "output_check"
kind = "sph"
t_end = 2e-6
times = [0.0, 1e-6, 2e-6]
dt_out = 1e-7
[sph]
length = 0.01
spacing = 1e-4
p_initial = 1.519875e7
probes = [0, 99, 0.005]
[eos]
closure = "tait"
)";

}  // namespace

TEST_CASE("a run writes the output folder of the contract", "[output]") {
  const fs::path dir = fs::temp_directory_path() / "bubbly-output-test";
  fs::remove_all(dir);
  ParticleSimulation sim(test::scene_from(scene_text));
  const RunSummary r = sim.run(dir.string(), false);
  REQUIRE(r.status == "ok");
  for (const char* f :
       {"snapshots.h5", "snapshots.xdmf", "probes.csv", "summary.json", "scene.toml"})
    CHECK(fs::exists(dir / f));

  // summary.json
  const auto j = nlohmann::json::parse(read_file(dir / "summary.json"));
  CHECK(j["scene"] == "output_check");
  CHECK(j["status"] == "ok");
  CHECK(j["particles"] == 100);
  CHECK(j["steps"].get<long>() == r.steps);
  CHECK(j["t_end"] == 2e-6);
  CHECK(j.contains("wall_seconds"));
  CHECK(j.contains("particle_steps_per_second"));

  // snapshots.h5: /snapshots/NNNNNN with a time attribute and the fluid fields, x as N x dim.
  hid_t file = H5Fopen((dir / "snapshots.h5").c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
  REQUIRE(file >= 0);
  const double expected_times[] = {0.0, 1e-6, 2e-6};
  for (int k = 0; k < 3; ++k) {
    const std::string group = fmt::format("/snapshots/{:06d}", k);
    hid_t g = H5Gopen2(file, group.c_str(), H5P_DEFAULT);
    REQUIRE(g >= 0);
    double t = -1;
    hid_t a = H5Aopen(g, "time", H5P_DEFAULT);
    H5Aread(a, H5T_NATIVE_DOUBLE, &t);
    H5Aclose(a);
    CHECK(t == expected_times[k]);
    for (const char* field : {"x", "v", "m", "rho", "p"}) {
      INFO(group << "/" << field);
      REQUIRE(H5Lexists(g, field, H5P_DEFAULT) > 0);
      hid_t d = H5Dopen2(g, field, H5P_DEFAULT);
      hid_t space = H5Dget_space(d);
      hsize_t dims[2] = {0, 0};
      const int rank = H5Sget_simple_extent_dims(space, dims, nullptr);
      CHECK(dims[0] == 100);
      const bool vector = std::string(field) == "x" || std::string(field) == "v";
      CHECK(rank == (vector ? 2 : 1));
      if (vector) CHECK(dims[1] == 1);
      H5Sclose(space);
      H5Dclose(d);
    }
    // No bubbles in this scene: no bubble fields. No internal fields either.
    for (const char* absent : {"R", "Rdot", "p_gas", "K", "c"})
      CHECK(H5Lexists(g, absent, H5P_DEFAULT) == 0);
    H5Gclose(g);
  }
  H5Fclose(file);

  // probes.csv: a header with the sums and the probe particles' fields, one row per dt_out.
  std::ifstream probes(dir / "probes.csv");
  std::string header;
  std::getline(probes, header);
  CHECK(header.rfind("t,mass,momentum,wall_impulse,ambient_impulse,W_ambient,E_kinetic,E_liquid",
                     0) == 0);
  CHECK(header.find(",p_99") != std::string::npos);
  CHECK(header.find(",v_50") != std::string::npos);  // position 0.005 m -> particle 50
  int rows = 0;
  for (std::string line; std::getline(probes, line);) ++rows;
  CHECK(rows == 21);

  // The resolved scene repeats the run exactly.
  const Registry registry = builtin_registry();
  ParticleSimulation again(registry.load((dir / "scene.toml").string()));
  again.run_quiet();
  const double* p1 = sim.store().data("p");
  const double* p2 = again.store().data("p");
  for (std::size_t i = 0; i < 100; ++i) CHECK(p1[i] == p2[i]);

  // XDMF names every snapshot file.
  const std::string xdmf = read_file(dir / "snapshots.xdmf");
  CHECK(xdmf.find("snapshots/000002.h5:/p") != std::string::npos);
}

namespace {

/// A stepper that takes steps of 0.3 up to each target and records what the scheduler asks
/// of it, to hold the scheduler to Stepper::continue_to's contract (framework/scheduler.hpp).
struct RecordingStepper final : Stepper {
  struct Run {
    double target, t_stop;
    long max_steps;
    Clock clock;
  };
  std::vector<std::string> calls;
  std::vector<Run> announced, ran;
  Clock clock_now{0.0, 0.0, 0};

  void run_to(double target, double t_stop, long max_steps, const StepRule&,
              Clock& clock) override {
    calls.emplace_back("run_to");
    ran.push_back({target, t_stop, max_steps, clock});
    while (clock.t < target && clock.t < t_stop && (max_steps < 0 || clock.steps < max_steps)) {
      const bool lands = clock.t + 0.3 >= target;
      clock.last_dt = lands ? target - clock.t : 0.3;
      clock.t = lands ? target : clock.t + 0.3;
      ++clock.steps;
    }
    clock_now = clock;
  }
  void synchronise() override { calls.emplace_back("synchronise"); }
  void continue_to(double target, double t_stop, long max_steps, const StepRule&) override {
    calls.emplace_back("continue_to");
    announced.push_back({target, t_stop, max_steps, clock_now});
  }
};

struct OutputCounter final : Observer {
  int series_rows = 0, snapshots = 0;
  void series(double) override { ++series_rows; }
  void snapshot(double) override { ++snapshots; }
};

}  // namespace

TEST_CASE("the scheduler announces each next interval before the output and then runs it",
          "[output]") {
  // Stepper::continue_to lets a stepper start the next interval's steps behind the fields it
  // hands over for an output (the resident layer on a GPU). The scheduler's side: announced
  // just before the output's synchronise(), only where run_to comes next, and that run_to is
  // the one announced, from the same clock; the outputs are those of a run without it.
  for (const long max_steps : {-1L, 4L}) {
    SchedulerSettings s;
    s.t_end = 2.0;
    s.dt_out = 0.5;
    s.times = {1.0, 2.0};
    s.max_steps = max_steps;
    Scheduler scheduler(s, {});
    RecordingStepper stepper;
    scheduler.set_stepper(&stepper);
    OutputCounter out;
    scheduler.run(0.0, &out);
    INFO("max_steps " << max_steps);
    // Two steps an interval of 0.5 (0.3, then 0.2 to land): max_steps 4 ends at t = 1.
    const std::size_t intervals = max_steps < 0 ? 4 : 2;
    REQUIRE(stepper.ran.size() == intervals);
    CHECK(out.series_rows == static_cast<int>(intervals) + 1);
    CHECK(out.snapshots == (max_steps < 0 ? 2 : 1));
    // Every interval's run_to was announced, at the output before it, and the last output's
    // synchronise() had none (no run_to follows).
    REQUIRE(stepper.announced.size() == intervals);
    for (std::size_t k = 0; k < intervals; ++k) {
      CHECK(stepper.announced[k].target == stepper.ran[k].target);
      CHECK(stepper.announced[k].t_stop == stepper.ran[k].t_stop);
      CHECK(stepper.announced[k].max_steps == stepper.ran[k].max_steps);
      CHECK(stepper.announced[k].clock.t == stepper.ran[k].clock.t);
      CHECK(stepper.announced[k].clock.steps == stepper.ran[k].clock.steps);
    }
    // The order of the calls: announce, synchronise, run_to, ..., and at the end the last
    // output's synchronise and the loop's.
    std::vector<std::string> expected;
    for (std::size_t k = 0; k < intervals; ++k)
      expected.insert(expected.end(), {"continue_to", "synchronise", "run_to"});
    expected.insert(expected.end(), {"synchronise", "synchronise"});
    CHECK(stepper.calls == expected);
  }
}
