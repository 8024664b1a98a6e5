// The scene language: bad files refused with exit code 2 naming the file and the key,
// overrides, defaults, and docs/scene-keys.md generated from the declarations.
#include <catch2/catch.hpp>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "framework/errors.hpp"
#include "command.hpp"
#include "support.hpp"

using namespace bubbly;

namespace {

using test::CommandResult;
using test::run_bubbly;

std::string read_file(const std::string& path) {
  std::ifstream in(path);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

}  // namespace

TEST_CASE("bad scene files are refused with exit code 2, naming the file and the key",
          "[scene]") {
  struct Bad {
    const char* file;
    const char* key;   // what the message must name
    const char* what;  // and a word of the reason
  };
  const Bad cases[] = {
      {"unknown_key.toml", "sph.spaceing", "did you mean 'sph.spacing'"},
      {"wrong_type.toml", "sph.length", "expected a number"},
      {"negative_spacing.toml", "sph.spacing", "(0, inf)"},
      {"missing_required.toml", "sph.p_initial", "missing required key"},
      {"time_beyond_end.toml", "times", "beyond t_end"},
      {"inactive_module_key.toml", "eos.p_void", "active only when"},
      {"bad_choice.toml", "sph.kernel", "one of"},
      {"unknown_table.toml", "bubbles", "unknown table"},
      {"syntax_error.toml", "", "TOML syntax error"},
      {"spacing_not_divisor.toml", "sph.spacing", "whole number of spacings"},
  };
  const std::string dir = std::string(BUBBLY_SOURCE_DIR) + "/tests/data/bad_scenes/";
  const std::string out = (std::filesystem::temp_directory_path() / "bubbly-bad-scene").string();
  for (const Bad& b : cases) {
    const CommandResult r = run_bubbly("run " + dir + b.file + " -q -o " + out);
    INFO(b.file << ": " << r.output);
    CHECK(r.code == exit_bad_scene);
    CHECK(r.output.find(b.file) != std::string::npos);
    if (*b.key) CHECK(r.output.find(std::string("'") + b.key + "'") != std::string::npos);
    CHECK(r.output.find(b.what) != std::string::npos);
  }
  // Nothing was run, so nothing was written.
  CHECK_FALSE(std::filesystem::exists(out + "/summary.json"));
}

TEST_CASE("overrides from the command line are validated like the file", "[scene]") {
  const std::string scene = std::string(BUBBLY_SOURCE_DIR) + "/cases/liquid_release_1d.toml";
  const Registry registry = builtin_registry();
  const Scene s = registry.load(scene, {"sph.spacing=5e-5", "sph.kernel=wendland_c2"});
  CHECK(s.real("sph.spacing") == 5e-5);
  CHECK(s.string("sph.kernel") == "wendland_c2");
  CHECK(s.name() == "liquid_release_1d");
  CHECK_THROWS_AS(registry.load(scene, {"sph.spacing=-1"}), SceneError);
  CHECK_THROWS_AS(registry.load(scene, {"sph.nonsense=1"}), SceneError);
  const CommandResult r = run_bubbly("run " + scene + " -q --set sph.cfl=7");
  CHECK(r.code == exit_bad_scene);
  CHECK(r.output.find("'sph.cfl'") != std::string::npos);
}

TEST_CASE("defaults are filled in and only active modules' keys exist", "[scene]") {
  const Scene s = test::scene_from(test::seed_liquid_layer(1e-3, 1e-6));
  CHECK(s.real("sph.h_factor") == 1.3);
  CHECK(s.string("sph.kernel") == "cubic_spline");
  CHECK(s.string("eos.closure") == "tait");
  CHECK(s.is_active("sph"));
  CHECK_FALSE(s.is_active("eos.void"));
  CHECK_FALSE(s.has("eos.p_void"));
  const Scene cut = test::scene_from(test::seed_liquid_layer(1e-3, 1e-6), {"eos.closure=cutoff"});
  CHECK(cut.is_active("eos.void"));
  CHECK_FALSE(cut.is_active("bubble"));
  CHECK(cut.string("eos.p_void") == "zero");
}

TEST_CASE("docs/scene-keys.md is generated from the declarations", "[scene][docs]") {
  const std::string doc = read_file(std::string(BUBBLY_SOURCE_DIR) + "/docs/scene-keys.md");
  INFO("regenerate with: build/app/bubbly keys > docs/scene-keys.md");
  CHECK(doc == builtin_registry().keys_markdown());
}

TEST_CASE("a Courant number past the predictor-corrector's measured limit is warned of",
          "[scene]") {
  // The limit is a measurement (docs/stability.md, "The hydrodynamic step"), not a closed form:
  // this checks that a user choosing such a step hears of it, and that a Verlet scene at the
  // same step is not warned of.
  const Registry registry = builtin_registry();
  const auto warnings = [&](const std::vector<std::string>& overrides) {
    std::FILE* f = std::tmpfile();
    REQUIRE(f != nullptr);
    const Scene s = test::scene_from(test::seed_liquid_layer(1e-3, 1e-6), overrides);
    registry.build(s, Log(Log::Level::warning, f));
    std::rewind(f);
    std::string text;
    for (int c = std::fgetc(f); c != EOF; c = std::fgetc(f)) text.push_back(static_cast<char>(c));
    std::fclose(f);
    return text;
  };
  CHECK(warnings({}).empty());
  CHECK(warnings({"sph.cfl=0.4"}).empty());
  const std::string past = warnings({"sph.cfl=0.6"});
  CHECK(past.find("warning: sph.cfl = 0.6 with the predictor-corrector") != std::string::npos);
  CHECK(warnings({"sph.cfl=1", "sph.time_integrator=verlet"}).empty());
}
