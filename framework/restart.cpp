#include "framework/restart.hpp"

#include <fmt/format.h>

#include <cmath>
#include <csignal>
#include <cstdlib>
#include <filesystem>
#include <sstream>

namespace bubbly {

namespace fs = std::filesystem;

std::vector<ModuleKeys> checkpoint_module_keys() {
  ModuleKeys every{"checkpoint",
                   "When a run writes its checkpoint (checkpoint/state.ckpt in the output "
                   "folder), from which `bubbly run SCENE --restart DIR` continues it bit for bit. "
                   "The latest complete checkpoint survives a crash. With backend = \"cuda\" "
                   "a checkpoint is written at an output time, where the layer's state comes "
                   "back from the device.",
                   {},
                   {}};
  const std::string t = "checkpoint";
  every.keys.push_back(KeySpec::real(t, "interval", "s",
                                     "simulated time between checkpoints (0: none by simulated "
                                     "time)")
                           .at_least(0)
                           .fallback(0.0));
  every.keys.push_back(KeySpec::real(t, "wall_interval", "s",
                                     "wall-clock time between checkpoints (0: none by wall time)")
                           .at_least(0)
                           .fallback(600.0));
  ModuleKeys layer{"checkpoint.snapshots",
                   "Checkpoints at the snapshot times of a layer scene.",
                   {{{"", "kind", {"sph", "grid"}}}},
                   {}};
  layer.keys.push_back(
      KeySpec::boolean(t, "at_snapshots", "write a checkpoint after every snapshot")
          .fallback(true));
  return {every, layer};
}

std::string checkpoint_path(const std::string& dir) {
  return (fs::path(dir) / "checkpoint" / "state.ckpt").string();
}

CheckpointReader read_run_checkpoint(const std::string& dir) {
  const std::string path = checkpoint_path(dir);
  if (!fs::exists(path))
    throw CheckpointError(
        fmt::format("{}: no checkpoint to restart from (a run writes one at "
                    "its snapshot times and [checkpoint] intervals)",
                    path));
  return CheckpointReader::open(path);
}

CheckpointPolicy CheckpointPolicy::from_scene(const Scene& scene) {
  CheckpointPolicy p;
  p.interval_ = scene.real("checkpoint.interval");
  p.wall_interval_ = scene.real("checkpoint.wall_interval");
  p.at_snapshots_ =
      scene.is_active("checkpoint.snapshots") && scene.boolean("checkpoint.at_snapshots");
  if (const char* kill = std::getenv("BUBBLY_TEST_KILL_AFTER_CHECKPOINTS"))
    p.kill_after_ = std::strtol(kill, nullptr, 10);
  return p;
}

bool CheckpointPolicy::due(double t, bool snapshot_written) const {
  if (snapshot_written && at_snapshots_) return true;
  if (interval_ > 0 && t >= last_t_ + interval_) return true;
  if (wall_interval_ > 0 &&
      std::chrono::duration<double>(std::chrono::steady_clock::now() - last_wall_).count() >=
          wall_interval_)
    return true;
  return false;
}

void CheckpointPolicy::resumed_at(double t) {
  last_t_ = t;
  last_wall_ = std::chrono::steady_clock::now();
}

void CheckpointPolicy::written(double t) {
  resumed_at(t);
  if (kill_after_ > 0 && ++written_ == kill_after_) std::raise(SIGKILL);
}

void check_checkpoint_scene(const CheckpointReader& in, const Scene& scene) {
  in.section("scene");
  const std::string theirs = in.text("resolved");
  const std::string ours = scene.resolved_text();
  if (theirs == ours) return;
  std::istringstream a(theirs), b(ours);
  std::string la, lb;
  int line = 0;
  while (true) {
    ++line;
    const bool ga = static_cast<bool>(std::getline(a, la));
    const bool gb = static_cast<bool>(std::getline(b, lb));
    if (!ga && !gb) break;
    if (!ga) la = "(nothing)";
    if (!gb) lb = "(nothing)";
    if (la != lb) break;
  }
  throw CheckpointError(fmt::format(
      "{}: the checkpoint belongs to another scene (resolved scene, line {}: the checkpoint has "
      "'{}', {} gives '{}'); restart with the scene and --set of the run that wrote it",
      in.origin(), line, la, scene.file(), lb));
}

void save_run_state(CheckpointWriter& out, const Scene& scene, const ParticleStore& store,
                    const std::vector<const Module*>& modules, const SchedulerState& st) {
  out.section("scene");
  out.text("resolved", scene.resolved_text());
  out.text("kind", scene.string("kind"));

  out.section("fields");
  std::vector<std::string> names;
  for (const auto* f : store.fields()) names.push_back(f->name);
  out.texts("names", names);
  out.integer("count", static_cast<std::int64_t>(store.size()));
  for (const auto* f : store.fields())
    out.reals("data/" + f->name, store.data(f->name),
              store.size() * static_cast<std::size_t>(f->components));

  std::vector<std::string> module_names;
  for (const auto* m : modules) module_names.push_back(m->name());
  out.section("modules");
  out.texts("names", module_names);
  for (const auto* m : modules) {
    out.section("module/" + m->name());
    m->save(out);
  }

  out.section("scheduler");
  out.real("t0", st.t0);
  out.real("t", st.t);
  out.real("last_dt", st.last_dt);
  out.integer("steps", st.steps);
  out.integer("next_snapshot", static_cast<std::int64_t>(st.next_snapshot));
  out.integer("series_index", st.series_index);
}

SchedulerState restore_run_state(const CheckpointReader& in, const Scene& scene,
                                 ParticleStore& store, const std::vector<Module*>& modules,
                                 const SchedulerSettings& settings) {
  check_checkpoint_scene(in, scene);

  in.section("fields");
  std::vector<std::string> ours;
  for (const auto* f : store.fields()) ours.push_back(f->name);
  if (in.texts("names") != ours)
    in.fail("names", "the fields differ from this scene's (written by another version?)");
  if (in.integer("count") != static_cast<std::int64_t>(store.size()))
    in.fail("count",
            fmt::format("{} particles, this scene has {}", in.integer("count"), store.size()));
  for (const auto* f : store.fields())
    in.reals("data/" + f->name, store.data(f->name),
             store.size() * static_cast<std::size_t>(f->components));

  std::vector<std::string> module_names;
  for (const auto* m : modules) module_names.push_back(m->name());
  in.section("modules");
  if (in.texts("names") != module_names)
    in.fail("names", "the modules differ from this scene's (written by another version?)");
  for (auto* m : modules) {
    in.section("module/" + m->name());
    m->restore(in);
  }

  in.section("scheduler");
  SchedulerState st;
  st.t0 = in.real("t0");
  st.t = in.real("t");
  st.last_dt = in.real("last_dt");
  constexpr std::int64_t many = std::int64_t{1} << 53;  // far beyond any run, far from overflow
  st.steps = in.integer("steps", 0, many);
  st.next_snapshot = static_cast<std::size_t>(
      in.integer("next_snapshot", 0, static_cast<std::int64_t>(settings.times.size())));
  st.series_index = in.integer("series_index", 0, many);
  if (!std::isfinite(st.t0) || !std::isfinite(st.t) || !(st.t >= st.t0) ||
      !(st.t <= settings.t_end * (1 + 1e-9)))
    in.fail("t", fmt::format("time {} outside the run [{}, {}]", st.t, st.t0, settings.t_end));
  if (!(st.last_dt >= 0.0) || !std::isfinite(st.last_dt))
    in.fail("last_dt", fmt::format("step {} is not a step", st.last_dt));
  return st;
}

}  // namespace bubbly
