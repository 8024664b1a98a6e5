#include "framework/particle_simulation.hpp"

#include <cmath>
#include <cstdlib>
#include <stdexcept>
#include <string>

#include "framework/output.hpp"

namespace bubbly {

SchedulerSettings scheduler_settings(const Scene& scene) {
  SchedulerSettings s;
  s.t_end = scene.real("t_end");
  s.times = scene.reals("times");
  s.dt_out = series_interval(scene);
  s.splitting = scene.string("sph.splitting");
  return s;
}

std::vector<std::size_t> resolve_probes(const Scene& scene, const std::string& key,
                                        std::size_t count, double spacing) {
  std::vector<std::size_t> out;
  const toml::node* n = scene.node(key);
  if (!n) return out;
  auto add = [&](const toml::node& e) {
    std::size_t index = 0;
    if (e.is_integer()) {
      const auto i = e.as_integer()->get();
      if (i < 0 || static_cast<std::size_t>(i) >= count)
        scene.fail(key, fmt::format("particle index {} is outside 0..{}", i, count - 1));
      index = static_cast<std::size_t>(i);
    } else {
      // A position (m): the particle that starts nearest to it.
      const double x = e.as_floating_point()->get();
      const double k = std::floor(x / spacing);
      if (x < 0 || k >= static_cast<double>(count))
        scene.fail(key, fmt::format("position {:g} m is outside the layer", x));
      index = static_cast<std::size_t>(k);
    }
    out.push_back(index);
  };
  if (n->is_array())
    for (const auto& e : *n->as_array()) add(e);
  else
    add(*n);
  return out;
}

namespace {

/// The closure the scene names ([eos] closure); the three-stage one needs the gas settings.
std::unique_ptr<Closure> make_closure(const Scene& scene) {
  if (scene.string("eos.closure") == "three_stage")
    return std::make_unique<ThreeStageClosure>(GasPhaseSettings::from_scene(scene));
  return make_liquid_closure(scene);
}

}  // namespace

ParticleSimulation::ParticleSimulation(const Scene& scene, bool take_device)
    : scene_(scene),
      settings_(SphSettings::from_scene(scene)),
      closure_(make_closure(scene)),
      sph_(make_sph_operator(settings_, *closure_)),
      scheduler_(scheduler_settings(scene), {}) {
  // Only what the scene models exists: the gas phase's operators and fields come with its
  // closure.
  const std::string closure = scene.string("eos.closure");
  if (closure == "three_stage") {
    auto& three = static_cast<ThreeStageClosure&>(*closure_);
    before_.push_back(
        std::make_unique<GasPhaseOperator>(GasPhaseSettings::from_scene(scene), three, *sph_));
  } else if (closure == "two_phase") {
    after_.push_back(std::make_unique<ConcentrationInterpolant>(*sph_));
  }
  for (const Module* m : modules()) store_.declare(m->name(), m->fields());
  store_.allocate(sph_->particle_count(), scene.file());
  closure_->bind(store_);
  for (Operator* op : operators()) op->bind(store_);
  // The gas phase first: the hydrodynamics' initial pressure reads its fields.
  for (Operator* op : operators()) op->initialise(0.0);
  scheduler_ = Scheduler(scheduler_settings(scene), operators());
  probes_ = resolve_probes(scene, "sph.probes", sph_->particle_count(), settings_.spacing);
  // backend = "cuda": the whole coupled step on the GPU, the particle data resident there.
  // With gas-phase laws the bubble batch goes to the GPU alone (the resident layer carries
  // the (R, R') bubble only): GasPhaseOperator takes the device.
  const bool laws = closure == "three_stage" && !scene.strings("bubble.laws").empty();
  // A test hook (docs/stability.md): BUBBLY_TEST_EMULATE_DEVICE=1 runs the device's phases on
  // the host, the same steps to the bit, for the tests of a cuda run on a machine without one.
  const char* emulate = std::getenv("BUBBLY_TEST_EMULATE_DEVICE");
  const bool on_host = emulate && std::string(emulate) == "1";
  const bool cuda = on_host ? scene.string("backend") == "cuda" : cuda_backend(scene);
  if (cuda && take_device && !laws)
    make_resident(on_host ? ResidentLayer::Where::host : ResidentLayer::Where::device);
}

void ParticleSimulation::make_resident(ResidentLayer::Where where, bool fused_multiply_add,
                                       bool own_device) {
  check_resident_layer_scene(scene_);
  auto& three = static_cast<ThreeStageClosure&>(*closure_);
  auto& gas = static_cast<GasPhaseOperator&>(*before_.front());
  try {
    resident_ = std::make_unique<ResidentLayer>(
        where, store_, *sph_, three, gas, settings_, scene_.string("sph.splitting") == "strang",
        fused_multiply_add, own_device, scene_.string("cuda_layout"));
  } catch (const std::invalid_argument& e) {
    scene_.fail("cuda_layout", e.what());  // a layout this layer cannot take
  }
  scheduler_.set_stepper(resident_.get());
}

void ParticleSimulation::emulate_resident_layer() {
  if (scene_.string("eos.closure") != "three_stage")
    scene_.fail("eos.closure", "the resident layer carries the three-stage scheme only");
  make_resident(ResidentLayer::Where::host);
}

void ParticleSimulation::use_device_layer(bool fused_multiply_add) {
  if (scene_.string("eos.closure") != "three_stage")
    scene_.fail("eos.closure", "the resident layer carries the three-stage scheme only");
  resident_.reset();  // one device layer at a time
  make_resident(ResidentLayer::Where::device, fused_multiply_add);
}

std::vector<Operator*> ParticleSimulation::operators() const {
  std::vector<Operator*> ops;
  for (const auto& op : before_) ops.push_back(op.get());
  ops.push_back(sph_.get());
  for (const auto& op : after_) ops.push_back(op.get());
  return ops;
}

std::vector<const Module*> ParticleSimulation::modules() const {
  std::vector<const Module*> m{closure_.get()};
  for (Operator* op : operators()) m.push_back(op);
  return m;
}

Sums ParticleSimulation::sums() const {
  Sums s;
  for (const Module* m : modules()) m->sums(s);
  return s;
}

Sums ParticleSimulation::counters() const {
  Sums s;
  for (const Module* m : modules()) m->counters(s);
  if (resident_) resident_->counters(s);
  return s;
}

const EventTable* ParticleSimulation::events() const {
  for (const Module* m : modules())
    if (const EventTable* t = m->events()) return t;
  return nullptr;
}

void ParticleSimulation::run_quiet(long max_steps, Observer* observer) {
  SchedulerSettings s = scheduler_settings(scene_);
  s.max_steps = max_steps;
  scheduler_ = Scheduler(s, operators());
  scheduler_.set_stepper(resident_.get());
  scheduler_.run(0.0, observer);
}

std::unique_ptr<RunOutput> ParticleSimulation::make_output(const std::string& out_dir,
                                                           bool progress) const {
  auto out = std::make_unique<RunOutput>(out_dir, scene_, store_, modules(), probes_,
                                         settings_.dimension, progress);
  add_layer_counters(*out);
  return out;
}

void ParticleSimulation::add_layer_counters(RunOutput& output) const {
  output.add_counters([this](Sums& s) {
    if (resident_) resident_->counters(s);
  });
}

RunSummary ParticleSimulation::run(const std::string& out_dir, bool progress) {
  RunOutput output(out_dir, scene_, store_, modules(), probes_, settings_.dimension, progress);
  add_layer_counters(output);
  return run_to_output(scheduler_, output);
}

RunSummary ParticleSimulation::restart(const std::string& dir, bool progress) {
  const CheckpointReader in = read_run_checkpoint(dir);
  const SchedulerState state = restore(in);
  RunOutput output(dir, scene_, store_, modules(), probes_, settings_.dimension, progress, &in);
  add_layer_counters(output);
  return run_to_output(scheduler_, output, &state);
}

SchedulerState ParticleSimulation::restore(const CheckpointReader& in) {
  scheduler_ = Scheduler(scheduler_settings(scene_), operators());
  scheduler_.set_stepper(resident_.get());
  return restore_run_state(in, scene_, store_, mutable_modules(), scheduler_.settings());
}

std::vector<Module*> ParticleSimulation::mutable_modules() {
  std::vector<Module*> m{closure_.get()};
  for (Operator* op : operators()) m.push_back(op);
  return m;
}

}  // namespace bubbly
