// The bubbly command: run a scene (or continue one from its checkpoint), a study of many, an
// ensemble of many on the GPU, the verification cases, print the scene keys, run benchmarks.
// Exit codes follow design.md: 0 ok, 1 other error (a failed validation check), 2 bad scene,
// usage or checkpoint, 3 a run stopped by a failed particle.
#include <fmt/core.h>

#include <CLI/CLI.hpp>
#include <chrono>
#include <filesystem>
#include <iostream>
#include <string>
#include <vector>

#include "app/study.hpp"
#include "framework/checkpoint.hpp"
#include "framework/errors.hpp"
#include "framework/log.hpp"
#include "framework/registry.hpp"
#include "framework/restart.hpp"
#include "framework/validation.hpp"

namespace bubbly {
int run_bench(const std::string& suite, long systems, std::vector<std::string> passthrough,
              const Log& log);
int run_ensemble(const std::string& file, const std::vector<std::string>& vary,
                 const std::vector<std::string>& overrides, std::string out_dir, const Log& log);
}  // namespace bubbly

namespace {

int run_scene(const std::string& file, std::string out_dir,
              const std::vector<std::string>& overrides, const std::string& restart_dir,
              bool quiet) {
  using namespace bubbly;
  const Log log(quiet ? Log::Level::warning : Log::Level::info);
  const Registry registry = builtin_registry();
  Scene scene = registry.load(file, overrides);
  // A checkpoint of another scene is refused before the build, which may take a device.
  if (!restart_dir.empty()) check_checkpoint_scene(read_run_checkpoint(restart_dir), scene);
  auto sim = registry.build(scene, log);
  if (!restart_dir.empty()) {
    // A continued run writes into the folder of the run it continues, nowhere else.
    namespace fs = std::filesystem;
    if (!out_dir.empty() && fs::weakly_canonical(out_dir) != fs::weakly_canonical(restart_dir))
      throw SceneError("", "",
                       fmt::format("--restart {} continues into that folder; -o {} names "
                                   "another",
                                   restart_dir, out_dir));
    log.info("bubbly: continuing {} in {}", file, restart_dir);
    out_dir = restart_dir;
  } else if (out_dir.empty()) {
    out_dir = (std::filesystem::path("out") / scene.name()).string();
  }
  if (restart_dir.empty()) log.info("bubbly: running {} -> {}", file, out_dir);
  const RunSummary r =
      restart_dir.empty() ? sim->run(out_dir, !quiet) : sim->restart(out_dir, !quiet);
  if (r.status != "ok") {
    log.error("{} (snapshots so far are in {})", RunFailure::describe(r.failure), out_dir);
    return exit_run_failed;
  }
  log.info("bubbly: done, {} steps in {:.2f} s", r.steps, r.wall_seconds);
  return exit_ok;
}

/// `bubbly validate`: every case of verification.md that framework/validation.cpp runs, a
/// table of measured against expected, exit 1 when any check fails.
int run_validate(bool quick) {
  using namespace bubbly::validation;
  std::vector<Check> all;
  for (const Case& c : cases()) {
    const auto start = std::chrono::steady_clock::now();
    const std::vector<Check> checks = c.run(quick);
    const double seconds =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    long failed = 0;
    for (const Check& k : checks) failed += k.pass() ? 0 : 1;
    fmt::print(stderr, "validate: {} ({}): {} checks, {} failed, {:.1f} s\n", c.name, c.source,
               checks.size(), failed, seconds);
    all.insert(all.end(), checks.begin(), checks.end());
  }
  fmt::print("{}", table(all));
  long failed = 0;
  for (const Check& k : all) failed += k.pass() ? 0 : 1;
  fmt::print("\n{} of {} checks passed{}\n", all.size() - static_cast<std::size_t>(failed),
             all.size(), quick ? " (--quick: the coarse versions)" : "");
  return failed == 0 ? bubbly::exit_ok : bubbly::exit_error;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"bubbly: decompression of bubbly liquids with SPH and per-particle stiff ODEs"};
  app.require_subcommand(1);
  app.set_version_flag("--version", "bubbly 0.1.0");

  auto* run = app.add_subcommand("run", "run a scene file");
  std::string scene_file, out_dir, restart_dir;
  std::vector<std::string> overrides;
  bool quiet = false;
  run->add_option("SCENE", scene_file, "scene file (TOML)")->required();
  run->add_option("-o,--output", out_dir, "output folder (default out/<scene name>)");
  run->add_option("--set", overrides, "override a scene key: table.key=value (repeatable)");
  run->add_option("--restart", restart_dir,
                  "continue the run in this output folder from its checkpoint (the same scene "
                  "and --set), appending to its files as the uninterrupted run would have");
  run->add_flag("-q,--quiet", quiet, "no progress line, warnings and errors only");

  auto* study = app.add_subcommand(
      "study", "a sweep of scene keys: one run per point, a table of cost and error, a plot");
  bubbly::StudyOptions study_options;
  study->add_option("STUDY", study_options.file, "study file (TOML, docs/study.md)")->required();
  study->add_option("-o,--output", study_options.out_dir,
                    "output folder (default out/<study name>)");
  study
      ->add_option("-j,--jobs", study_options.jobs,
                   "cores the points take at once on this host, each its scene's threads "
                   "(default: the host's cores, shared among the MPI ranks on it)")
      ->check(CLI::PositiveNumber);
  study->add_flag("!--no-plot", study_options.plot, "write the table only, no study.png");
  study->add_flag("-q,--quiet", study_options.quiet, "warnings and errors only");

  auto* validate = app.add_subcommand(
      "validate",
      "the verification cases (docs/validation.md): a pass/fail table, exit 1 on a "
      "failure");
  bool quick = false;
  validate->add_flag("--quick", quick, "coarse versions of the cases (minutes on two cores)");
  auto* ensemble = app.add_subcommand(
      "ensemble", "many variants of one SPH scene at once on the GPU, one thread block each");
  std::string ensemble_file, ensemble_out;
  std::vector<std::string> ensemble_vary, ensemble_set;
  bool ensemble_quiet = false;
  ensemble->add_option("SCENE", ensemble_file, "the scene file (.toml)")->required();
  ensemble
      ->add_option("--vary", ensemble_vary,
                   "KEY=V1,V2,...: the members take every combination of the values")
      ->required();
  ensemble->add_option("--set", ensemble_set, "override a key of every member: table.key=value");
  ensemble->add_option("-o,--out", ensemble_out, "output folder (default out/<name>_ensemble)");
  ensemble->add_flag("-q,--quiet", ensemble_quiet, "warnings and errors only");

  auto* keys = app.add_subcommand("keys", "print every scene key (Markdown, docs/scene-keys.md)");

  auto* bench = app.add_subcommand("bench",
                                   "performance figures (Google Benchmark, JSON with "
                                   "--benchmark_format=json)");
  std::string suite = "sph";
  std::vector<std::string> passthrough;
  bench
      ->add_option("SUITE", suite, "what to measure: sph, ode, layer (the coupled step on the GPU)")
      ->check(CLI::IsMember({"sph", "ode", "layer"}));
  long systems = 100000;
  bench->add_option("--systems", systems, "ode: systems per batch (default 1e5)")
      ->check(CLI::PositiveNumber);
  bench->allow_extras();

  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int code = app.exit(e);
    return code == 0 ? 0 : bubbly::exit_bad_scene;
  }

  try {
    if (*run) return run_scene(scene_file, out_dir, overrides, restart_dir, quiet);
    if (*study) return bubbly::run_study(study_options);
    if (*validate) return run_validate(quick);
    if (*ensemble)
      return bubbly::run_ensemble(
          ensemble_file, ensemble_vary, ensemble_set, ensemble_out,
          bubbly::Log(ensemble_quiet ? bubbly::Log::Level::warning : bubbly::Log::Level::info));
    if (*keys) {
      std::cout << bubbly::builtin_registry().keys_markdown();
      return bubbly::exit_ok;
    }
    if (*bench) return bubbly::run_bench(suite, systems, bench->remaining(), bubbly::Log());
  } catch (const bubbly::SceneError& e) {
    fmt::print(stderr, "error: {}\n", e.what());
    return bubbly::exit_bad_scene;
  } catch (const bubbly::CheckpointError& e) {
    fmt::print(stderr, "error: {}\n", e.what());
    return bubbly::exit_bad_scene;
  } catch (const std::exception& e) {
    fmt::print(stderr, "error: {}\n", e.what());
    return bubbly::exit_error;
  }
  return bubbly::exit_ok;
}
