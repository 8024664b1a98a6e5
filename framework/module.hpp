#pragma once
// The module interface. A module adapts physics laws to particle fields: it declares the
// fields it reads and writes, takes pointers to them once they exist, and then either derives
// fields pointwise (a Closure, such as the equation of state) or advances the state over a
// time step (an Operator, composed by the scheduler's splitting). Virtual calls happen once
// per stage, never per particle.
#include <cstddef>
#include <limits>
#include <string>
#include <utility>
#include <vector>

#include "framework/checkpoint.hpp"
#include "framework/fields.hpp"

namespace bubbly {

/// Named global sums a module contributes to probes.csv (mass, momentum, energy terms...).
using Sums = std::vector<std::pair<std::string, double>>;

/// The global sums every layer operator (SPH, grid) reports, under the names the tools read.
struct LayerSums {
  double mass, momentum, wall_impulse, ambient_impulse, W_ambient, E_kinetic, E_liquid;
  void append_to(Sums& out) const {
    out.emplace_back("mass", mass);
    out.emplace_back("momentum", momentum);
    out.emplace_back("wall_impulse", wall_impulse);
    out.emplace_back("ambient_impulse", ambient_impulse);
    out.emplace_back("W_ambient", W_ambient);
    out.emplace_back("E_kinetic", E_kinetic);
    out.emplace_back("E_liquid", E_liquid);
  }
};

/// Rows of a CSV file a module appends to as events happen (stage changes...); the output
/// writes the new rows out at every output time and at the end.
struct EventTable {
  std::string file;
  std::string header;
  std::vector<std::string> rows;
};

class Module {
 public:
  virtual ~Module() = default;
  virtual std::string name() const = 0;
  virtual std::vector<FieldUse> fields() const = 0;
  /// Called once the store is allocated: take pointers to the fields used.
  virtual void bind(ParticleStore& store) = 0;
  /// Global sums at the current state, appended to `out`.
  virtual void sums(Sums& /*out*/) const {}
  /// Work counters over the run (ODE steps, RHS evaluations...) for summary.json.
  virtual void counters(Sums& /*out*/) const {}
  /// Events this module records, or none.
  virtual const EventTable* events() const { return nullptr; }
  /// The module's own state beyond the store's fields (accumulators, step sizes, orderings,
  /// event rows...): everything a restarted run needs to take exactly the steps the
  /// uninterrupted one takes. The writer and reader are in this module's section already.
  /// A module whose whole state is in the fields keeps these defaults. restore() checks what
  /// it reads (sizes, ranges) and throws CheckpointError on anything off.
  virtual void save(CheckpointWriter& /*out*/) const {}
  virtual void restore(const CheckpointReader& /*in*/) {}
};

/// An event table's rows in a checkpoint (the module that owns the table calls these).
inline void save_rows(CheckpointWriter& out, const EventTable& table) {
  out.texts(table.file, table.rows);
}
inline void restore_rows(const CheckpointReader& in, EventTable& table) {
  table.rows = in.texts(table.file);
}

/// Derives fields pointwise from others: p and the signal speed c from rho (and K, R).
class Closure : public Module {
 public:
  /// Evaluates particles [0, n) of the bound store.
  virtual void evaluate(std::size_t n) = 0;
  /// The mixture density in equilibrium at pressure p (initial state of a layer).
  virtual double equilibrium_density(double p) const = 0;
  /// Specific elastic energy of particle i relative to the outside pressure p_out, J/kg.
  virtual double specific_energy(std::size_t i, double p_out) const = 0;
};

/// Advances part of the state over one step; the scheduler composes operators.
class Operator : public Module {
 public:
  /// Sets initial values of the fields this operator writes.
  virtual void initialise(double /*t0*/) {}
  virtual void advance(double t, double dt) = 0;
  /// The largest stable step at the current state (CFL for the hydrodynamics).
  virtual double stable_step() const { return std::numeric_limits<double>::infinity(); }
  /// Called after every complete step, whatever the splitting (counters, checks).
  virtual void finish_step(double /*t*/) {}
  /// Brings derived fields up to date with the state before they are read (output, sums).
  virtual void synchronise() {}
  /// After every operator's synchronise(): fields derived from what other operators bring up
  /// to date there (an interpolant over the end state's positions, densities and K).
  virtual void after_synchronise() {}
};

}  // namespace bubbly
