#include "framework/output.hpp"

#include <fmt/format.h>
#include <hdf5.h>
#include <unistd.h>

#include <algorithm>
#include <cctype>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <stdexcept>

namespace bubbly {

namespace fs = std::filesystem;

namespace {

std::string snapshot_name(std::size_t k) { return fmt::format("{:06d}", k); }

void check(herr_t status, const char* what) {
  if (status < 0) throw std::runtime_error(std::string("HDF5: ") + what + " failed");
}

/// A creation property list without the modification times HDF5 records by default: the same
/// data then gives the same bytes (a restarted run's snapshots equal the uninterrupted run's).
hid_t untimed(hid_t property_class) {
  const hid_t plist = H5Pcreate(property_class);
  check(H5Pset_obj_track_times(plist, false), "property list");
  return plist;
}

void write_dataset(hid_t file, const std::string& name, const double* data, hsize_t rows,
                   hsize_t cols, bool matrix) {
  const hsize_t dims[2] = {rows, cols};
  hid_t space = H5Screate_simple(matrix ? 2 : 1, dims, nullptr);
  const hid_t dcpl = untimed(H5P_DATASET_CREATE);
  hid_t set = H5Dcreate2(file, name.c_str(), H5T_IEEE_F64LE, space, H5P_DEFAULT, dcpl, H5P_DEFAULT);
  H5Pclose(dcpl);
  if (set < 0) throw std::runtime_error("HDF5: cannot create dataset " + name);
  check(H5Dwrite(set, H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, data), "write");
  H5Dclose(set);
  H5Sclose(space);
}

void write_time_attribute(hid_t object, double t) {
  hid_t space = H5Screate(H5S_SCALAR);
  hid_t attr = H5Acreate2(object, "time", H5T_IEEE_F64LE, space, H5P_DEFAULT, H5P_DEFAULT);
  check(H5Awrite(attr, H5T_NATIVE_DOUBLE, &t), "attribute");
  H5Aclose(attr);
  H5Sclose(space);
}

}  // namespace

void write_file_atomically(const std::string& path, const std::string& text) {
  const std::string tmp = path + ".tmp";
  {
    std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
    if (!out) throw std::runtime_error("cannot write " + tmp);
    out << text;
    out.flush();
    if (!out) throw std::runtime_error("cannot write " + tmp);
  }
  // On the disk before it takes the old file's name: a power cut then leaves one or the other.
  sync_to_disk(tmp);
  fs::rename(tmp, path);
}

RunOutput::RunOutput(std::string dir, const Scene& scene, const ParticleStore& store,
                     std::vector<const Module*> modules, std::vector<std::size_t> probes,
                     int dimension, bool progress, const CheckpointReader* resume)
    : dir_(std::move(dir)),
      scene_(scene),
      store_(store),
      modules_(std::move(modules)),
      probes_(std::move(probes)),
      dim_(dimension),
      progress_(0.0, scene.real("t_end"), progress),
      checkpoints_(CheckpointPolicy::from_scene(scene)) {
  fs::create_directories(fs::path(dir_) / "snapshots");
  fs::create_directories(fs::path(dir_) / "checkpoint");
  H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);  // errors are reported by return codes
  events_written_.assign(modules_.size(), 0);
  if (resume) {
    resume_from(*resume);
    return;
  }
  // Stale results of an earlier run in the same folder would be mixed with ours. Its
  // checkpoint goes first: a crash in between must not leave it beside files it does not
  // describe.
  for (const auto& e : fs::directory_iterator(fs::path(dir_) / "checkpoint")) fs::remove(e.path());
  sync_to_disk((fs::path(dir_) / "checkpoint").string());
  for (const char* f : {"snapshots.h5", "snapshots.xdmf", "probes.csv", "summary.json"})
    fs::remove(fs::path(dir_) / f);
  for (std::size_t k = 0; k < modules_.size(); ++k)
    if (const EventTable* e = modules_[k]->events()) {
      std::ofstream out(fs::path(dir_) / e->file, std::ios::trunc);
      out << e->header << "\n";
    }
  for (const auto& e : fs::directory_iterator(fs::path(dir_) / "snapshots")) fs::remove(e.path());
  if (scene.is_active("run.layer")) energy_rise_limit_ = scene.real("energy_rise_limit");
  write_file_atomically((fs::path(dir_) / "scene.toml").string(), scene.resolved_text());
  write_master();
}

void RunOutput::resume_from(const CheckpointReader& in) {
  const fs::path dir(dir_);
  // Cuts `file` back to the `bytes` the checkpointed state had written to it; a shorter file
  // is not the one the checkpoint was written beside.
  auto cut_back = [&](const std::string& record, const std::string& file, std::int64_t bytes) {
    const fs::path path = dir / file;
    std::error_code ec;
    const auto size = fs::file_size(path, ec);
    if (ec || size < static_cast<std::uintmax_t>(bytes))
      in.fail(record, fmt::format("{} has {} bytes, the checkpoint counts on {}: it is not the "
                                  "folder the checkpoint was written in",
                                  path.string(), ec ? 0 : size, bytes));
    fs::resize_file(path, static_cast<std::uintmax_t>(bytes));
  };
  constexpr std::int64_t many = std::int64_t{1} << 53;
  in.section("scheduler");
  checkpoints_.resumed_at(in.real("t"));

  in.section("output");
  snapshot_times_ = in.reals("snapshot_times");
  if (snapshot_times_.size() > scene_.reals("times").size())
    in.fail("snapshot_times", "more snapshots than the scene has times");
  const auto probes_bytes = in.integer("probes_bytes", 0, many);
  // The energy check's reference, so that the continued run judges a rise from the same start.
  double energy_check[5];
  in.reals("energy_check", energy_check, 5);
  have_energy_ = energy_check[0] != 0.0;
  energy0_ = energy_check[1];
  energy_scale_ = energy_check[2];
  energy_low_ = energy_check[3];
  energy_gain_ = energy_check[4];
  if (probes_bytes > 0) {
    cut_back("probes_bytes", "probes.csv", probes_bytes);
    probes_file_ = std::fopen((dir / "probes.csv").c_str(), "a");
    if (!probes_file_) throw std::runtime_error("cannot write probes.csv in " + dir_);
  } else {
    fs::remove(dir / "probes.csv");
  }
  for (std::size_t k = 0; k < modules_.size(); ++k) {
    const EventTable* e = modules_[k]->events();
    if (!e) continue;
    const std::string key = fmt::format("events/{}/{}", k, e->file);
    events_written_[k] = static_cast<std::size_t>(
        in.integer(key + "/rows", 0, static_cast<std::int64_t>(e->rows.size())));
    cut_back(key + "/bytes", e->file, in.integer(key + "/bytes", 0, many));
  }
  // Snapshots the checkpointed state had written must be there; later ones (and temporaries
  // a kill left behind) are the continued run's to write again.
  for (std::size_t k = 0; k < snapshot_times_.size(); ++k)
    if (!fs::exists(dir / "snapshots" / (snapshot_name(k) + ".h5")))
      in.fail("snapshot_times", fmt::format("snapshot {} is missing from {}", snapshot_name(k),
                                            (dir / "snapshots").string()));
  // The index first, linking only those: the old one may link the later snapshots, and a kill
  // between their removal and a new index would leave it pointing at files that are gone.
  write_master();
  for (const auto& e : fs::directory_iterator(dir / "snapshots")) {
    const std::string name = e.path().filename().string();
    const bool ours =
        name.size() == 9 && name.compare(6, 3, ".h5") == 0 &&
        std::all_of(name.begin(), name.begin() + 6,
                    [](char c) { return std::isdigit(static_cast<unsigned char>(c)) != 0; }) &&
        std::stoul(name.substr(0, 6)) < snapshot_times_.size();
    if (!ours) fs::remove(e.path());
  }
  for (const auto& e : fs::directory_iterator(dir / "checkpoint"))
    if (e.path().extension() == ".tmp") fs::remove(e.path());
  fs::remove(dir / "summary.json");
  write_file_atomically((dir / "scene.toml").string(), scene_.resolved_text());
}

void RunOutput::step_done(const SchedulerState& state) {
  const bool snapshot = snapshot_in_step_;
  snapshot_in_step_ = false;
  if (checkpoints_.due(state.t, snapshot)) write_checkpoint(state);
}

void RunOutput::write_checkpoint(const SchedulerState& state) {
  // What the checkpoint says was written must be on the disk before the checkpoint is.
  write_events();
  std::int64_t probes_bytes = 0;
  if (probes_file_) {
    std::fflush(probes_file_);
    ::fsync(::fileno(probes_file_));
    probes_bytes = static_cast<std::int64_t>(std::ftell(probes_file_));
  }
  CheckpointWriter out;
  save_run_state(out, scene_, store_, modules_, state);
  out.section("output");
  out.reals("snapshot_times", snapshot_times_);
  out.integer("probes_bytes", probes_bytes);
  const double energy_check[5] = {have_energy_ ? 1.0 : 0.0, energy0_, energy_scale_, energy_low_,
                                  energy_gain_};
  out.reals("energy_check", energy_check, 5);
  for (std::size_t k = 0; k < modules_.size(); ++k) {
    const EventTable* e = modules_[k]->events();
    if (!e) continue;
    const fs::path path = fs::path(dir_) / e->file;
    sync_to_disk(path.string());
    const std::string key = fmt::format("events/{}/{}", k, e->file);
    out.integer(key + "/rows", static_cast<std::int64_t>(events_written_[k]));
    out.integer(key + "/bytes", static_cast<std::int64_t>(fs::file_size(path)));
  }
  out.commit(checkpoint_path(dir_));
  checkpoints_.written(state.t);
}

RunOutput::~RunOutput() {
  if (probes_file_) std::fclose(probes_file_);
}

void RunOutput::series(double t) {
  Sums sums;
  for (const auto* m : modules_) m->sums(sums);
  std::vector<const FieldSpec*> scalars;
  for (const auto* f : store_.fields())
    if (f->components == 1 || f->name == "x" || f->name == "v") scalars.push_back(f);
  if (!probes_file_) {
    probes_file_ = std::fopen((fs::path(dir_) / "probes.csv").c_str(), "w");
    if (!probes_file_) throw std::runtime_error("cannot write probes.csv in " + dir_);
    std::string header = "t";
    for (const auto& [name, value] : sums) header += "," + name;
    for (std::size_t p : probes_)
      for (const auto* f : scalars) header += fmt::format(",{}_{}", f->name, p);
    fmt::print(probes_file_, "{}\n", header);
  }
  std::string row = fmt::format("{:.10e}", t);
  for (const auto& [name, value] : sums) row += fmt::format(",{:.12e}", value);
  for (std::size_t p : probes_)
    for (const auto* f : scalars) row += fmt::format(",{:.12e}", store_.data(f->name)[p]);
  fmt::print(probes_file_, "{}\n", row);
  std::fflush(probes_file_);  // a crash keeps every finished row
  write_events();
  check_energy(t, sums);
}

void RunOutput::check_energy(double t, const Sums& sums) {
  // The energy of the layer (design: kinetic + elastic + gas + bubble kinetic, less the work
  // of the ambient pressure) never grows; what a stable run loses is the artificial
  // viscosity's dissipation. A rise is a step too long for the scheme (docs/stability.md):
  // stop the run rather than hand out a result that looks valid. The scale is the largest of
  // the initial energy, the ambient's work and the kinetic energy, so that a layer starting
  // at rest near zero energy is judged against the energy that flows through it.
  double energy = 0.0, work = 0.0, kinetic = 0.0;
  bool any = false;
  for (const auto& [name, value] : sums) {
    if (name.rfind("E_", 0) == 0) energy += value, any = true;
    if (name == "W_ambient") work = value;
    if (name == "E_kinetic") kinetic = value;
  }
  if (!any) return;
  energy -= work;
  if (!have_energy_) {
    have_energy_ = true;
    energy0_ = energy_low_ = energy;
  }
  energy_scale_ = std::max({energy_scale_, std::abs(energy0_), std::abs(work), kinetic});
  // The gain, the rise above the lowest energy reached so far, shows a scheme that puts
  // energy back after the viscosity took some, which the check against E0 misses until the
  // gain outgrows the loss (docs/stability.md, "The hydrodynamic step"). Reported, not checked.
  energy_low_ = std::min(energy_low_, energy);
  if (std::isfinite(energy))
    energy_gain_ = std::max(energy_gain_, (energy - energy_low_) / energy_scale_);
  if (!(energy_rise_limit_ > 0.0)) return;
  const double rise = (energy - energy0_) / energy_scale_;
  if (std::isfinite(rise) && rise <= energy_rise_limit_) return;
  // Name the fastest particle: where the kinetic energy that appeared from nowhere sits.
  const double* v = store_.data("v");
  std::size_t fastest = 0;
  for (std::size_t i = 1; i < store_.size(); ++i)
    if (std::abs(v[i]) > std::abs(v[fastest])) fastest = i;
  throw RunFailure({static_cast<long>(fastest), t, "energy",
                    fmt::format("the layer's energy rose by {:.3g} of its scale {:.6g} J/m^2 "
                                "(energy_rise_limit {:g}; the fastest particle is named): the "
                                "step is too long for the scheme, lower the cfl "
                                "(docs/stability.md)",
                                rise, energy_scale_, energy_rise_limit_)});
}

void RunOutput::write_events() {
  for (std::size_t k = 0; k < modules_.size(); ++k) {
    const EventTable* e = modules_[k]->events();
    if (!e || events_written_[k] == e->rows.size()) continue;
    std::ofstream out(fs::path(dir_) / e->file, std::ios::app);
    for (std::size_t r = events_written_[k]; r < e->rows.size(); ++r) out << e->rows[r] << "\n";
    events_written_[k] = e->rows.size();
  }
}

void RunOutput::snapshot(double t) {
  const std::size_t k = snapshot_times_.size();
  const fs::path final_path = fs::path(dir_) / "snapshots" / (snapshot_name(k) + ".h5");
  const fs::path tmp_path = final_path.string() + ".tmp";
  const hsize_t n = store_.size();
  const hid_t fcpl = untimed(H5P_FILE_CREATE);
  hid_t file = H5Fcreate(tmp_path.c_str(), H5F_ACC_TRUNC, fcpl, H5P_DEFAULT);
  H5Pclose(fcpl);
  if (file < 0) throw std::runtime_error("cannot create " + tmp_path.string());
  write_time_attribute(file, t);
  std::vector<double> rows;
  for (const auto* f : store_.fields()) {
    if (!f->output) continue;
    const double* d = store_.data(f->name);
    const auto comps = static_cast<hsize_t>(f->components);
    if (comps == 1 && !f->vector) {
      write_dataset(file, f->name, d, n, 1, false);
      continue;
    }
    // Stored component-major, written N x components.
    rows.assign(n * comps, 0.0);
    for (hsize_t i = 0; i < n; ++i)
      for (hsize_t c = 0; c < comps; ++c) rows[i * comps + c] = d[c * n + i];
    write_dataset(file, f->name, rows.data(), n, comps, true);
  }
  if (dim_ < 3) {  // viewers want 3D points
    rows.assign(n * 3, 0.0);
    const double* x = store_.data("x");
    for (hsize_t i = 0; i < n; ++i)
      for (int c = 0; c < dim_; ++c) rows[i * 3 + static_cast<hsize_t>(c)] = x[c * n + i];
    write_dataset(file, "xyz", rows.data(), n, 3, true);
  }
  check(H5Fflush(file, H5F_SCOPE_GLOBAL), "flush");
  H5Fclose(file);
  sync_to_disk(tmp_path.string());  // complete on the disk before it has its name
  fs::rename(tmp_path, final_path);
  snapshot_times_.push_back(t);
  snapshot_in_step_ = true;
  write_master();
  write_events();
}

void RunOutput::write_master() {
  // snapshots.h5 only links the finished files; it is itself replaced atomically.
  const fs::path path = fs::path(dir_) / "snapshots.h5";
  const std::string tmp = path.string() + ".tmp";
  const hid_t fcpl = untimed(H5P_FILE_CREATE), gcpl = untimed(H5P_GROUP_CREATE);
  hid_t file = H5Fcreate(tmp.c_str(), H5F_ACC_TRUNC, fcpl, H5P_DEFAULT);
  H5Pclose(fcpl);
  if (file < 0) {
    H5Pclose(gcpl);
    throw std::runtime_error("cannot create " + tmp);
  }
  hid_t group = H5Gcreate2(file, "snapshots", H5P_DEFAULT, gcpl, H5P_DEFAULT);
  H5Pclose(gcpl);
  for (std::size_t k = 0; k < snapshot_times_.size(); ++k) {
    const std::string target = "snapshots/" + snapshot_name(k) + ".h5";
    check(H5Lcreate_external(target.c_str(), "/", group, snapshot_name(k).c_str(), H5P_DEFAULT,
                             H5P_DEFAULT),
          "external link");
  }
  H5Gclose(group);
  H5Fclose(file);
  sync_to_disk(tmp);
  fs::rename(tmp, path);

  // XDMF: a temporal collection of polyvertex grids over the same files.
  std::string x;
  x += "<?xml version=\"1.0\" ?>\n<Xdmf Version=\"3.0\">\n<Domain>\n";
  x += "<Grid Name=\"particles\" GridType=\"Collection\" CollectionType=\"Temporal\">\n";
  const std::size_t n = store_.size();
  for (std::size_t k = 0; k < snapshot_times_.size(); ++k) {
    const std::string file_name = "snapshots/" + snapshot_name(k) + ".h5";
    x += fmt::format("<Grid Name=\"{}\" GridType=\"Uniform\">\n<Time Value=\"{:.12e}\"/>\n",
                     snapshot_name(k), snapshot_times_[k]);
    x += fmt::format("<Topology TopologyType=\"Polyvertex\" NumberOfElements=\"{}\"/>\n", n);
    x += fmt::format(
        "<Geometry GeometryType=\"XYZ\"><DataItem Dimensions=\"{} 3\" NumberType=\"Float\" "
        "Precision=\"8\" Format=\"HDF\">{}:/{}</DataItem></Geometry>\n",
        n, file_name, dim_ < 3 ? "xyz" : "x");
    for (const auto* f : store_.fields()) {
      if (!f->output) continue;
      const bool vec = f->vector || f->components > 1;
      x += fmt::format(
          "<Attribute Name=\"{}\" AttributeType=\"{}\" Center=\"Node\"><DataItem "
          "Dimensions=\"{}{}\" NumberType=\"Float\" Precision=\"8\" "
          "Format=\"HDF\">{}:/{}</DataItem></Attribute>\n",
          f->name,
          f->components == 3   ? "Vector"
          : f->components == 1 ? "Scalar"
                               : "Matrix",
          n, vec ? fmt::format(" {}", f->components) : "", file_name, f->name);
    }
    x += "</Grid>\n";
  }
  x += "</Grid>\n</Domain>\n</Xdmf>\n";
  write_file_atomically((fs::path(dir_) / "snapshots.xdmf").string(), x);
}

void RunOutput::write_summary(const RunSummary& r) {
  progress_.finish();
  write_events();
  nlohmann::ordered_json j;
  j["scene"] = scene_.name();
  j["status"] = r.status;
  if (r.status != "ok") {
    j["failure"] = {{"particle", r.failure.particle},
                    {"time", r.failure.time},
                    {"quantity", r.failure.quantity},
                    {"reason", r.failure.reason}};
  }
  j["particles"] = store_.size();
  j["steps"] = r.steps;
  j["t_end"] = scene_.real("t_end");
  j["t_reached"] = r.t_reached;
  j["wall_seconds"] = r.wall_seconds;
  j["particle_steps_per_second"] =
      r.wall_seconds > 0
          ? static_cast<double>(r.steps) * static_cast<double>(store_.size()) / r.wall_seconds
          : 0.0;
  j["snapshots"] = snapshot_times_;
  if (have_energy_) j["energy_gain"] = energy_gain_;
  Sums sums;
  for (const auto* m : modules_) m->sums(sums);
  for (const auto& [name, value] : sums) j["final"][name] = value;
  Sums counters;
  for (const auto* m : modules_) m->counters(counters);
  for (const auto& source : counter_sources_) source(counters);
  for (const auto& [name, value] : counters) j["counters"][name] = value;
  write_file_atomically((fs::path(dir_) / "summary.json").string(), j.dump(2) + "\n");
}

RunSummary run_to_output(Scheduler& scheduler, RunOutput& output, const SchedulerState* resume) {
  RunSummary summary;
  const auto start = std::chrono::steady_clock::now();
  try {
    if (resume)
      scheduler.resume(*resume, &output);
    else
      scheduler.run(0.0, &output);
  } catch (const RunFailure& f) {
    summary.status = "failed";
    summary.failure = f.failure();
  }
  summary.steps = scheduler.steps();
  summary.t_reached = scheduler.time();
  summary.wall_seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  output.write_summary(summary);
  return summary;
}

}  // namespace bubbly
