// bubbly study (docs/study.md): the points a study file gives, and the error of a point against
// the reference.
#include <catch2/catch.hpp>
#include <filesystem>
#include <fstream>

#include "framework/study.hpp"

using namespace bubbly;
namespace fs = std::filesystem;

namespace {

fs::path fresh_dir(const std::string& name) {
  const fs::path d = fs::temp_directory_path() / ("bubbly-study-" + name);
  fs::remove_all(d);
  fs::create_directories(d);
  return d;
}

void write_text(const fs::path& path, const std::string& text) {
  std::ofstream out(path);
  out << text;
}

std::string case_file(const std::string& name) {
  return std::string(BUBBLY_SOURCE_DIR) + "/cases/" + name;
}

}  // namespace

TEST_CASE(
    "study: the points are each sweep's product in the file's order; the finest is the "
    "reference",
    "[study]") {
  const fs::path dir = fresh_dir("points");
  write_text(dir / "s.toml", fmt::format(R"(scene = "{}"
set = ["t_end=5e-6", "times=[5e-6]", "sph.probes=[]"]
[[sweep]]
"sph.spacing" = [2.5e-4, 1.25e-4]
sph.cfl = [0.3, 0.2]
[[sweep]]
"sph.kernel" = ["wendland_c2"]
[[sweep]]  # point 0003 again: not run twice
"sph.cfl" = [0.2]
"sph.spacing" = [1.25e-4]
)",
                                         case_file("liquid_release_1d.toml")));
  const Study s = Study::load((dir / "s.toml").string(), builtin_registry());
  REQUIRE(s.points.size() == 5);
  CHECK(s.duplicates == 1);
  CHECK(s.columns == std::vector<std::string>{"sph.spacing", "sph.cfl", "sph.kernel"});
  const std::vector<std::vector<std::string>> values = {{"0.00025", "0.3", "cubic_spline"},
                                                        {"0.00025", "0.2", "cubic_spline"},
                                                        {"0.000125", "0.3", "cubic_spline"},
                                                        {"0.000125", "0.2", "cubic_spline"},
                                                        {"2.5e-05", "0.3", "wendland_c2"}};
  for (std::size_t i = 0; i < 5; ++i) {
    CHECK(s.points[i].id == fmt::format("{:04d}", i));
    CHECK(s.points[i].dir == "points/" + s.points[i].id);
    CHECK(s.points[i].values == values[i]);
  }
  CHECK(s.points[1].settings == std::vector<std::string>{"sph.spacing=0.00025", "sph.cfl=0.2"});
  CHECK(s.points[1].overrides.front() == "t_end=5e-6");
  // Smallest spacing first (the kernel point keeps the file's 2.5e-5), then the smallest cfl.
  CHECK(s.reference == 4);
  CHECK(s.compare_times == std::vector<double>{5e-6});    // the scene's times
  CHECK(s.fields == std::vector<std::string>{"p", "v"});  // no K without a gas phase
  CHECK(s.pressure_scale == Approx(1.519875e7 - 101325.0));
  // The scene a point's run will write, so that a finished run can be recognised.
  const Scene scene =
      builtin_registry().load(case_file("liquid_release_1d.toml"), s.points[3].overrides);
  CHECK(s.points[3].scene_text == scene.resolved_text());
}

TEST_CASE("study: errors interpolate the reference linearly in x, weighted by mass", "[study]") {
  // A linear field is interpolated exactly, whatever the two resolutions.
  Profile ref, point;
  for (int i = 0; i < 11; ++i) {
    ref.x.push_back(0.1 * i);
    ref.m.push_back(1.0);
  }
  std::vector<double> f;
  for (double x : ref.x) f.push_back(3.0 - 2.0 * x);
  ref.fields = {{"v", f}};
  point.x = {0.05, 0.33, 0.71, 1.2};  // the last beyond the reference: its end value
  point.m = {1.0, 1.0, 2.0, 4.0};
  point.fields = {{"v", {3.0 - 0.1, 3.0 - 0.66, 3.0 - 1.42 + 0.5, 3.0 - 2.0 * 1.0 + 0.25}}};
  const ErrorNorms e = profile_error(point, ref, "v", 2.0);
  CHECK(e.l1 == Approx((2.0 * 0.5 + 4.0 * 0.25) / 8.0 / 2.0).margin(1e-14));
  CHECK(e.linf == Approx(0.25).margin(1e-14));
  const ErrorNorms self = profile_error(ref, ref, "v", 1.0);
  CHECK(self.l1 == 0.0);
  CHECK(self.linf == 0.0);
  // Settings travel as TOML text and read back as the same values.
  const toml::table t = toml::parse("a = 1e-5\nb = 1.0\nc = \"x\\\"y\"\nd = [1, 2.5]\ne = 3");
  CHECK(toml_value_text(*t.get("a")) == "1e-05");
  CHECK(toml_value_text(*t.get("b")) == "1.0");
  CHECK(toml_value_text(*t.get("c")) == "\"x\\\"y\"");
  CHECK(toml_value_text(*t.get("d")) == "[1, 2.5]");
  CHECK(toml_value_text(*t.get("e")) == "3");
}
