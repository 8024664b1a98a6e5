// Checkpoint and restart (issue 6): a run killed and continued with `bubbly run SCENE --restart
// DIR` leaves the same output folder as the uninterrupted run, byte for byte (wall times in
// summary.json aside), for each scene kind; a run killed with SIGKILL at random moments leaves
// every snapshot and checkpoint present readable; bad checkpoints and restarts are refused with
// exit 2. The reference here is the uninterrupted run of the same executable: the claim tested
// is exactness, so the comparison is of bytes, with no tolerance.
#include <fcntl.h>
#include <hdf5.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <catch2/catch.hpp>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <random>
#include <sstream>
#include <thread>

#include "command.hpp"
#include "framework/checkpoint.hpp"

extern char** environ;

using namespace bubbly;
namespace fs = std::filesystem;

namespace {

std::string read_file(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

std::string case_file(const std::string& name) {
  return std::string(BUBBLY_SOURCE_DIR) + "/cases/" + name;
}

fs::path fresh_dir(const std::string& name) {
  const fs::path dir = fs::temp_directory_path() / ("bubbly-restart-" + name);
  fs::remove_all(dir);
  return dir;
}

/// Every file under `dir`, relative to it.
std::vector<std::string> files_under(const fs::path& dir) {
  std::vector<std::string> out;
  for (const auto& e : fs::recursive_directory_iterator(dir))
    if (e.is_regular_file()) out.push_back(fs::relative(e.path(), dir).string());
  std::sort(out.begin(), out.end());
  return out;
}

/// Whether two output folders hold the same files with the same bytes; in summary.json the
/// wall-clock figures may differ. Names the first difference.
std::string folder_difference(const fs::path& a, const fs::path& b) {
  const auto fa = files_under(a), fb = files_under(b);
  if (fa != fb) {
    std::string s = "different files:";
    for (const auto& f : fa) s += " " + f;
    s += " |";
    for (const auto& f : fb) s += " " + f;
    return s;
  }
  for (const auto& f : fa) {
    if (f == "summary.json") {
      auto ja = nlohmann::json::parse(read_file(a / f)),
           jb = nlohmann::json::parse(read_file(b / f));
      for (auto* j : {&ja, &jb}) {
        j->erase("wall_seconds");
        j->erase("particle_steps_per_second");
      }
      if (ja != jb)
        return "summary.json differs beyond the wall times: " + ja.dump() + " vs " + jb.dump();
      continue;
    }
    if (read_file(a / f) != read_file(b / f)) return f + " differs";
  }
  return "";
}

/// The lines of `file` (a CSV table: header and rows).
long line_count(const fs::path& file) {
  std::ifstream in(file);
  long rows = 0;
  for (std::string line; std::getline(in, line);) ++rows;
  return rows;
}

/// Runs `scene` with `sets` uninterrupted into `reference`, then again into `dir` killed by
/// SIGKILL right after its `kill_after`-th checkpoint and continued with --restart; returns
/// the difference between the two folders ("" when they are the same).
std::string killed_and_restarted(const std::string& scene, const std::string& sets,
                                 const fs::path& reference, const fs::path& dir, int kill_after) {
  const auto full = test::run_bubbly("run " + scene + " " + sets + " -q -o " + reference.string());
  REQUIRE(full.code == 0);
  const std::string killed_cmd = "run " + scene + " " + sets + " -q -o " + dir.string();
  const std::string cmd = "BUBBLY_TEST_KILL_AFTER_CHECKPOINTS=" + std::to_string(kill_after) + " " +
                          std::string(BUBBLY_BINARY_DIR) + "/app/bubbly " + killed_cmd +
                          " >/dev/null 2>&1";
  const int status = std::system(cmd.c_str());
  // The shell reports its child killed by signal 9 as exit status 128 + 9.
  REQUIRE(WIFEXITED(status));
  REQUIRE(WEXITSTATUS(status) == 128 + SIGKILL);
  REQUIRE(!fs::exists(dir / "summary.json"));
  const auto resumed =
      test::run_bubbly("run " + scene + " " + sets + " -q --restart " + dir.string());
  INFO(resumed.output);
  REQUIRE(resumed.code == 0);
  return folder_difference(reference, dir);
}

// The coupled seed scene (three-stage gas phase, Strang splitting) at 1/20 of its resolution,
// long enough for particles at both ends to pass K_switch (stage changes in stages.csv from
// 134 us on, at this resolution).
const std::string sph_scene = case_file("decompression_1d.toml");
const std::string sph_sets =
    "--set sph.spacing=1e-3 --set t_end=2e-4 --set times=[2e-5,1e-4,2e-4] --set dt_out=1e-6 "
    "--set sph.probes=[0,1,25,49] --set checkpoint.interval=1e-5";

}  // namespace

TEST_CASE("a restarted sph run equals the uninterrupted one, byte for byte", "[restart]") {
  const fs::path ref = fresh_dir("sph-ref");
  // Killed before any stage change, and between two of them (the 15th checkpoint is at ~150 us).
  for (int kill_after : {3, 15}) {
    const fs::path dir = fresh_dir("sph-" + std::to_string(kill_after));
    INFO("killed after checkpoint " << kill_after);
    CHECK(killed_and_restarted(sph_scene, sph_sets, ref, dir, kill_after) == "");
  }
  // The scene must exercise the gas phase's event rows across the restart.
  CHECK(line_count(ref / "stages.csv") > 1);
}

TEST_CASE("a restarted cuda run equals the uninterrupted one, byte for byte", "[restart]") {
  // The resident layer's phases run on the host (BUBBLY_TEST_EMULATE_DEVICE, the same steps
  // as the device's to the bit, tests/test_resident_layer.cpp): what is checked is that the
  // checkpoint written at an output time holds the layer's whole state (the fields, the last
  // sweep's rates, the gas phase's step state, the accumulators and counters) and that a
  // restart starts the layer from it. The device's own runs: tests/test_gpu_sph.cpp.
#if !defined(BUBBLY_HAVE_CUDA)
  // A build without the CUDA backend refuses backend = "cuda" (a scene error), emulated or not.
  std::printf("no CUDA backend in this build: the cuda restart is not tested\n");
  std::exit(77);
#endif
  REQUIRE(setenv("BUBBLY_TEST_EMULATE_DEVICE", "1", 1) == 0);
  const std::string sets = sph_sets + " --set backend=cuda";
  const fs::path ref = fresh_dir("cuda-ref");
  for (int kill_after : {3, 15}) {
    const fs::path dir = fresh_dir("cuda-" + std::to_string(kill_after));
    INFO("killed after checkpoint " << kill_after);
    CHECK(killed_and_restarted(sph_scene, sets, ref, dir, kill_after) == "");
  }
  unsetenv("BUBBLY_TEST_EMULATE_DEVICE");
  CHECK(line_count(ref / "stages.csv") > 1);
}

TEST_CASE("a restarted grid run equals the uninterrupted one, byte for byte", "[restart]") {
  const std::string sets =
      "--set grid.cells=100 --set grid.probes=[0,50,99] --set checkpoint.interval=4e-6";
  const fs::path ref = fresh_dir("grid-ref"), dir = fresh_dir("grid");
  CHECK(killed_and_restarted(case_file("decompression_1d_grid.toml"), sets, ref, dir, 4) == "");
}

TEST_CASE("a restarted bubble run equals the uninterrupted one, byte for byte", "[restart]") {
  SECTION("one bubble: bubble.csv") {
    const fs::path ref = fresh_dir("minnaert-ref"), dir = fresh_dir("minnaert");
    CHECK(killed_and_restarted(case_file("minnaert.toml"), "--set checkpoint.interval=7e-6", ref,
                               dir, 2) == "");
  }
  SECTION("a sweep: the maxima tracked across the restart") {
    const fs::path ref = fresh_dir("sweep-ref"), dir = fresh_dir("sweep");
    CHECK(killed_and_restarted(case_file("driven_keller_miksis.toml"),
                               "--set bubble.frequency=[2e4,1e5,5e5] --set "
                               "checkpoint.interval=2e-5",
                               ref, dir, 3) == "");
  }
}

namespace {

/// Opens every snapshot snapshots.h5 links and reads its time and positions; every file in
/// snapshots/ too. Returns the number of snapshots, or -1 if one does not open.
int readable_snapshots(const fs::path& dir) {
  H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);
  int count = 0;
  auto read_one = [](hid_t where, const std::string& name) {
    const hid_t g = H5Oopen(where, name.c_str(), H5P_DEFAULT);
    if (g < 0) return false;
    double t = -1;
    const hid_t a = H5Aopen(g, "time", H5P_DEFAULT);
    bool ok = a >= 0 && H5Aread(a, H5T_NATIVE_DOUBLE, &t) >= 0;
    if (a >= 0) H5Aclose(a);
    const hid_t d = H5Dopen2(g, "x", H5P_DEFAULT);
    if (d >= 0) {
      const hid_t space = H5Dget_space(d);
      std::vector<double> x(static_cast<std::size_t>(H5Sget_simple_extent_npoints(space)));
      ok = ok && H5Dread(d, H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, x.data()) >= 0;
      H5Sclose(space);
      H5Dclose(d);
    } else {
      ok = false;
    }
    H5Oclose(g);
    return ok && t >= 0;
  };
  const hid_t master = H5Fopen((dir / "snapshots.h5").c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
  if (master < 0) return -1;
  hsize_t links = 0;
  const hid_t group = H5Gopen2(master, "snapshots", H5P_DEFAULT);
  bool ok = group >= 0;
  if (ok) {
    H5G_info_t info;
    ok = H5Gget_info(group, &info) >= 0;
    links = info.nlinks;
    for (hsize_t k = 0; ok && k < links; ++k) {
      char name[64];
      ok = H5Lget_name_by_idx(group, ".", H5_INDEX_NAME, H5_ITER_INC, k, name, sizeof name,
                              H5P_DEFAULT) > 0 &&
           read_one(group, name);
    }
    H5Gclose(group);
  }
  H5Fclose(master);
  if (!ok) return -1;
  for (const auto& e : fs::directory_iterator(dir / "snapshots")) {
    if (e.path().extension() != ".h5") continue;  // a temporary a kill left is not a snapshot
    const hid_t f = H5Fopen(e.path().c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
    if (f < 0 || !read_one(f, "/")) return -1;
    H5Fclose(f);
    ++count;
  }
  return static_cast<int>(links) <= count ? count : -1;
}

pid_t spawn_bubbly(const std::vector<std::string>& args) {
  std::vector<std::string> all{std::string(BUBBLY_BINARY_DIR) + "/app/bubbly"};
  all.insert(all.end(), args.begin(), args.end());
  std::vector<char*> argv;
  for (auto& a : all) argv.push_back(a.data());
  argv.push_back(nullptr);
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  posix_spawn_file_actions_addopen(&actions, 1, "/dev/null", O_WRONLY, 0);
  posix_spawn_file_actions_addopen(&actions, 2, "/dev/null", O_WRONLY, 0);
  pid_t pid = -1;
  const int rc = posix_spawn(&pid, argv[0], &actions, nullptr, argv.data(), environ);
  posix_spawn_file_actions_destroy(&actions);
  REQUIRE(rc == 0);
  return pid;
}

}  // namespace

TEST_CASE("SIGKILL at random moments leaves every snapshot and checkpoint readable", "[restart]") {
  // A checkpoint every 0.5 us (every 4 steps or so) and a snapshot every 5 us: most of the
  // run's time is spent writing (each write is synced to the disk), so most kills land inside
  // a write. Each killed run is continued from its checkpoint (or started again if it died
  // before the first), killed again after a random time of up to a quarter of the whole run,
  // until one finishes; the folder it leaves must equal the uninterrupted run's.
  const std::vector<std::string> sets{
      "--set", "sph.spacing=1e-3",
      "--set", "t_end=4e-5",
      "--set", "times=[5e-6,1e-5,1.5e-5,2e-5,2.5e-5,3e-5,3.5e-5,4e-5]",
      "--set", "dt_out=1e-6",
      "--set", "sph.probes=[0,49]",
      "--set", "checkpoint.interval=5e-7"};
  const fs::path ref = fresh_dir("kill-ref"), dir = fresh_dir("kill");
  std::vector<std::string> args{"run", sph_scene, "-q"};
  args.insert(args.end(), sets.begin(), sets.end());
  std::string joined;
  for (const auto& a : args) joined += " " + a;
  const auto start = std::chrono::steady_clock::now();
  REQUIRE(test::run_bubbly(joined + " -o " + ref.string()).code == 0);
  const double full_seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();

  std::mt19937 rng(20261214);
  std::uniform_real_distribution<double> when(0.0, full_seconds / 4);
  int kills = 0, restarts = 0, checked_checkpoints = 0;
  bool finished = false;
  for (int attempt = 0; attempt < 40 && !finished; ++attempt) {
    std::vector<std::string> a = args;
    const bool resume = fs::exists(dir / "checkpoint" / "state.ckpt");
    a.insert(a.end(), {resume ? "--restart" : "-o", dir.string()});
    restarts += resume;
    const pid_t pid = spawn_bubbly(a);
    std::this_thread::sleep_for(std::chrono::duration<double>(when(rng)));
    kill(pid, SIGKILL);
    int status = 0;
    waitpid(pid, &status, 0);
    finished = WIFEXITED(status);
    if (finished) {
      REQUIRE(WEXITSTATUS(status) == 0);
      break;
    }
    REQUIRE(WIFSIGNALED(status));
    ++kills;
    INFO("after kill " << kills);
    // What a kill leaves must be readable: the checkpoint (if one was written yet) and every
    // snapshot (snapshots.h5 is written at the start, before any checkpoint).
    if (fs::exists(dir / "checkpoint" / "state.ckpt")) {
      CHECK_NOTHROW(CheckpointReader::open((dir / "checkpoint" / "state.ckpt").string()));
      ++checked_checkpoints;
    }
    if (fs::exists(dir / "snapshots.h5")) CHECK(readable_snapshots(dir) >= 0);
    const std::string xdmf = read_file(dir / "snapshots.xdmf");
    if (!xdmf.empty()) CHECK(xdmf.find("</Xdmf>") != std::string::npos);
  }
  if (!finished) {  // the last kill came too early every time: finish the run
    REQUIRE(test::run_bubbly(joined + " --restart " + dir.string()).code == 0);
  }
  INFO(kills << " kills, " << restarts << " restarts, " << checked_checkpoints
             << " checkpoints read");
  CHECK(kills >= 3);
  CHECK(checked_checkpoints >= 3);
  CHECK(readable_snapshots(dir) == 8);
  CHECK(folder_difference(ref, dir) == "");
}

TEST_CASE("restarts that cannot continue the run are refused with exit 2", "[restart]") {
  const fs::path dir = fresh_dir("refused");
  const std::string base = "run " + sph_scene + " " + sph_sets + " -q";
  REQUIRE(test::run_bubbly(base + " -o " + dir.string()).code == 0);
  const fs::path ckpt = dir / "checkpoint" / "state.ckpt";
  REQUIRE(fs::exists(ckpt));
  const std::string good = read_file(ckpt);

  SECTION("another scene") {
    const auto r = test::run_bubbly(base + " --set sph.cfl=0.2 --restart " + dir.string());
    CHECK(r.code == 2);
    CHECK_THAT(r.output, Catch::Contains("belongs to another scene") && Catch::Contains("cfl"));
  }
  SECTION("no checkpoint") {
    const fs::path empty = fresh_dir("refused-empty");
    fs::create_directories(empty);
    const auto r = test::run_bubbly(base + " --restart " + empty.string());
    CHECK(r.code == 2);
    CHECK_THAT(r.output, Catch::Contains("no checkpoint"));
  }
  SECTION("a truncated checkpoint") {
    std::ofstream(ckpt, std::ios::binary | std::ios::trunc) << good.substr(0, good.size() / 2);
    const auto r = test::run_bubbly(base + " --restart " + dir.string());
    CHECK(r.code == 2);
    CHECK_THAT(r.output, Catch::Contains("truncated or corrupt"));
  }
  SECTION("a corrupt checkpoint") {
    std::string bad = good;
    bad[bad.size() / 3] ^= 0x10;
    std::ofstream(ckpt, std::ios::binary | std::ios::trunc) << bad;
    const auto r = test::run_bubbly(base + " --restart " + dir.string());
    CHECK(r.code == 2);
    CHECK_THAT(r.output, Catch::Contains("checksum"));
  }
  SECTION("not a checkpoint") {
    std::ofstream(ckpt, std::ios::binary | std::ios::trunc) << "name = \"x\"\n";
    const auto r = test::run_bubbly(base + " --restart " + dir.string());
    CHECK(r.code == 2);
    CHECK_THAT(r.output, Catch::Contains("not a bubbly checkpoint"));
  }
  SECTION("a folder whose files are shorter than the checkpoint says") {
    fs::resize_file(dir / "probes.csv", 10);
    const auto r = test::run_bubbly(base + " --restart " + dir.string());
    CHECK(r.code == 2);
    CHECK_THAT(r.output, Catch::Contains("not the folder the checkpoint was written in"));
  }
  SECTION("another output folder") {
    const auto r = test::run_bubbly(base + " -o /tmp/elsewhere --restart " + dir.string());
    CHECK(r.code == 2);
  }
  SECTION("the CPU run's checkpoint with backend = cuda, before a device is asked for") {
    const auto r = test::run_bubbly(base + " --set backend=cuda --restart " + dir.string());
    CHECK(r.code == 2);
    CHECK_THAT(r.output, Catch::Contains("belongs to another scene"));
    CHECK_THAT(r.output, Catch::Contains("backend"));
  }
}

TEST_CASE("the checkpoint reader checks every record it is asked for", "[restart]") {
  CheckpointWriter w;
  w.section("a");
  w.real("x", 1.5);
  w.integers("i", std::vector<int>{1, 2, 3});
  w.texts("rows", {"one", "", "three"});
  w.text("name", "scene");
  const CheckpointReader r(w.bytes(), "memory");
  r.section("a");
  CHECK(r.real("x") == 1.5);
  CHECK(r.integers_as<int>("i", 0, 3, 3) == std::vector<int>{1, 2, 3});
  CHECK(r.texts("rows") == std::vector<std::string>{"one", "", "three"});
  CHECK(r.text("name") == "scene");
  CHECK(r.names("a") == std::vector<std::string>{"x", "i", "rows", "name"});
  CHECK_THROWS_AS(r.real("missing"), CheckpointError);
  CHECK_THROWS_AS(r.integer("x"), CheckpointError);                    // wrong type
  CHECK_THROWS_AS(r.integers_as<int>("i", 0, 2), CheckpointError);     // out of range
  CHECK_THROWS_AS(r.integers_as<int>("i", 0, 3, 4), CheckpointError);  // wrong size
  double two[2];
  CHECK_THROWS_AS(r.reals("x", two, 2), CheckpointError);
  // Every prefix of the file is refused, none read past its end.
  const std::string bytes = w.bytes();
  for (std::size_t n = 0; n < bytes.size(); ++n)
    CHECK_THROWS_AS(CheckpointReader(bytes.substr(0, n), "prefix"), CheckpointError);
}
