#pragma once
// The whole coupled step of a 1D SPH layer with the three-stage gas scheme, written once as a
// sequence of phases over the particles, for any executor:
//
//   HostExec  (this file)         a plain loop per phase: the host emulation of the kernel,
//                                 compared with the CPU operators in CI (tests/test_gpu_sph.cpp)
//   BlockExec (gpu/layer_exec.cuh) one thread block per layer, __syncthreads() between phases
//   ClusterExec (gpu/layer_exec.cuh) a thread-block cluster of up to 16 SMs, the cluster's
//                                 hardware barrier between phases (a single scene)
//   GridExec  (gpu/layer_exec.cuh) a cooperative grid, grid-wide sync between phases (large N)
//
// Each phase calls the same per-particle and per-pair functions of physics/ as the CPU
// operators (framework/sph_hydro.cpp, framework/gas_phase.cpp) and takes the CPU's steps in the
// CPU's order, so that the arithmetic is the same:
//
//   step rule (solvers/step_rule.hpp) -> bubbles dt/2 -> predictor -> cell list -> closure,
//   P/rho^2, max c -> pair sweep (neighbours in (cell, index) order, as the CPU's cell list
//   gives them) -> mirror wall -> outer surface -> boundary impulses -> corrector -> bubbles
//   dt/2 -> clock -> closure, stage 1 -> 2, cell rates (particles in position order), rate
//   filter, stage 2 <-> 3 -> checks.
//
// Sums whose order matters (the wall's and the ambient's force and power) are taken by one
// thread in the CPU's order; maxima and minima are exact in any order; counters are integers.
// Host and device code, no CUDA header: the executor supplies the parallelism.
#include <cmath>

#include "physics/host_device.hpp"
#include "physics/sph_boundaries.hpp"
#include "physics/sph_equations.hpp"
#include "physics/sph_time_step.hpp"
#include "physics/three_stage.hpp"
#include "solvers/ode.hpp"
#include "solvers/step_rule.hpp"

namespace bubbly::gpu {

/// The constants of one layer: what the CPU operators hold as settings and derived constants.
template <class Kernel, class Medium>
struct LayerModel {
  long n = 0;                     ///< particles
  SphPairRule<1, Kernel> pair{};  ///< kernel gradient with the lattice correction, viscosity
  double radius = 0.0;            ///< the kernel's support (the cell width), m
  double cfl = 0.3;
  double pressure_reference = 0.0;  ///< 0 (ambient on the outer boundary) or p_ambient (gauge)
  bool outer_only = true;           ///< surface_pressure = "outer"
  double p_ambient = 101325.0;
  double face = 1.0;  ///< spacing^(D-1): 1 in 1D
  ThreeStageLaw<Medium> law{};
  double K_switch = 0.2, rate_window = 1e-6, k_cap = 1.0 - 1e-9;
  bool hyperbolic = false, continuity_rate = false;
  ode::Tolerances<Medium::size> tol{};
  ode::StepControl ctl{};
  bool strang = true;   ///< sph.splitting: bubbles dt/2, hydrodynamics dt, bubbles dt/2; or Lie
  bool verlet = false;  ///< sph.time_integrator: Verlet, else the predictor-corrector
  /// bubble.ring_phase where the bubbles bound the step (K0 > 0), else 0: no bound.
  double ring_phase = 0.0;
};

/// One row of stages.csv, with the step and the loop (0: 1 -> 2, 1: 2 <-> 3) it was taken in,
/// so that the rows recorded in any order can be put in the CPU's.
struct StageEvent {
  long step;
  int loop;
  int particle;
  double t, from, to, K_before, K_after, p_before, p_after;
};

/// The order of the bubble counters (ode::Stats) in LayerScalars::stats.
enum LayerStat : int {
  layer_steps,
  layer_rejected,
  layer_rhs,
  layer_jac,
  layer_lu,
  layer_newton,
  layer_stat_count
};

enum LayerFailure : int { failure_none = 0, failure_density, failure_velocity, failure_bubble };

/// Barriers of a step timed apart (LayerScalars::phase_cycles); later ones share the last.
inline constexpr int layer_phase_slots = 16;
/// Warps whose work the phase timing tells apart (a cluster's most: 16 blocks of 128 threads).
inline constexpr int layer_max_timed_warps = 64;

/// The layer's scalars: the clock, the step bound's maxima, the boundary accumulators,
/// counters, events and the first failure. (The cell list's frame is every thread's own,
/// worked out from the extremes of x that a reduction gives them all: cell_frame.)
struct LayerScalars {
  double t, last_dt;
  long steps;
  double t_last;  ///< the gas phase's last finish_step
  double c_max, mu_max;
  double impulse, ambient_impulse, ambient_work;
  double wall_force, ambient_force, ambient_power;
  int have_rates, by_x_ready, near_count;
  /// Whether the last order by (cell, index) was still sorted at the sweep that checked it: 1
  /// from the predictor's phase, lowered to 0 by any item that found its successor out of order.
  int order_kept;
  /// Whether every particle's corrected state was admissible: 1 from the predictor's phase,
  /// lowered to 0 by any particle whose corrected state is not (sph_admissible).
  int corrected_ok;
  unsigned long long outer_count;  ///< entries of LayerArrays::outer (0 between sweeps)
  unsigned long long stats[layer_stat_count];
  unsigned long long event_count;
  int failure;           ///< LayerFailure
  int failure_particle;  ///< the particle that failed
  int bubble_failed;     ///< the lowest index whose bubble failed in the last call; n if none
  int failure_status;    ///< ode::Status of a bubble failure
  double failure_t, failure_value;
  int stopped_for_events;  ///< returned early: the event buffer needs draining
  /// Slots of the work order in use (LayerArrays::work, layer_work_order), and the last step
  /// at whose end a particle changed stage (-1: none since the start), after which the work
  /// order is made again at the next step's head.
  long n_work, stage_change_step;
  /// A diagnostic of the device executors (BUBBLY_GPU_PHASE_TIMES=1): when set, the lead
  /// thread adds the clock cycles from each barrier of a step to the next into
  /// phase_cycles[k], k the barrier's place in the step (the first, from the step's start).
  int time_phases;
  unsigned long long phase_cycles[layer_phase_slots];
  /// With time_phases, in the cluster layout, per barrier k of a step and warp w: the warp's
  /// cycles from the barrier before to its arrival at this one (its own work, on its own SM's
  /// clock), summed over the steps. A warp that arrives early waits for the slowest: the phase
  /// against the slowest warp's work is what the phase loses to the barrier; the slowest
  /// against the mean, what it loses to the spread of its work. Each warp adds its own with
  /// an atomic whose answer nobody waits for: a per-step maximum would need a thread to read
  /// and reset a slot at every barrier, and that thread's warp then pays the round trips in
  /// every phase.
  unsigned long long warp_work[layer_phase_slots][layer_max_timed_warps];
};

/// The arrays of one layer (host or device memory), n entries each unless said.
struct LayerArrays {
  // The store's fields.
  double *x, *v, *m, *rho, *p, *c, *R, *Rdot, *h_bubble, *stage, *K, *p_gas, *K3, *t3, *Kdot;
  // The operators' own state and scratch.
  double *acc, *drho, *pr2, *inv_rho2, *x0, *v0, *rho0, *rate, *near_force, *ambient_acc,
      *ambient_power;
  /// The closure's values before the predictor's phase evaluated it at the midpoint, for
  /// undoing that phase where a bubble of it fails (the CPU stops before its hydrodynamics).
  double *K_start, *p_start, *c_start, *p_gas_start;
  /// A stage-2 particle's closure at the step's end, taken in the corrector's phase by the
  /// thread that corrected it (layer_close_in_phase), for the closure's pass to store.
  double *K_end, *p_end, *c_end, *p_gas_end;
  /// The predictor-corrector's midpoint state, which its sweep reads (midpoint_view): x, v and
  /// rho keep the step's start until the corrector writes its end over them, so that a
  /// particle's corrector need not wait for the other particles' sweeps to have read it.
  double *x_mid, *v_mid, *rho_mid;
  /// A bubble's state before the predictor-corrector's second half-step, which its phase
  /// takes before the sweep's order is known to have held (layer_run_to): for taking it
  /// again where the order broke.
  double *R_half, *Rdot_half, *h_half;
  int *neighbours, *cell, *by_cell, *slot, *by_x, *entered, *outer;
  /// Each particle's place in by_x (its inverse), and for the closure's pass, which finishes
  /// the stage-2 particles in place: whether it finished particle i (1, or 2 where the filter
  /// started afresh; 0 not) and the filter's value before, should the order prove broken.
  int *x_place, *foam_finished;
  double* Kdot_before;
  /// The particle each slot of the per-particle phases takes, -1 for none: n +
  /// layer_work_padding entries (layer_work_order).
  int* work;
  double* bubble_t;    ///< time a failed bubble reached
  int* bubble_status;  ///< its ode::Status
  StageEvent* events;
  long event_capacity;
  LayerScalars* s;
};

/// Slots of the work order beyond a layer's n particles: where its stage-2 and stage-3
/// particles begin at a warp's first lane.
inline constexpr long layer_work_padding = 32;

/// The order in which the phases that work on each particle alone (the bubbles, the predictor,
/// the corrector, the closure) hand the particles to the executor's items: the stage-1
/// particles in index order, then, from the next multiple of 32 slots, the others in index
/// order, -1 in the slots between. A warp then holds bubble steps or the foam's and the lone
/// particles' closures, not both: the foam's closure is an iteration, and a warp holding both
/// kinds runs the two paths one after the other (docs/gpu-tuning-log.md, "Measured again: the
/// foam's closures moved, timed"). The identity where all particles are of one kind. Returns
/// the slots used, at most n + layer_work_padding - 1. One thread's loop: made only when a
/// stage changed.
BUBBLY_HD inline long layer_work_order(const double* stage, long n, int* work) {
  long bubbly = 0;
  for (long i = 0; i < n; ++i) bubbly += stage[i] == stage_bubbly ? 1 : 0;
  if (bubbly == 0 || bubbly == n) {
    for (long i = 0; i < n; ++i) work[i] = static_cast<int>(i);
    return n;
  }
  const long others = (bubbly + layer_work_padding - 1) / layer_work_padding * layer_work_padding;
  long b = 0, o = others;
  for (long i = 0; i < n; ++i) work[stage[i] == stage_bubbly ? b++ : o++] = static_cast<int>(i);
  for (long k = bubbly; k < others; ++k) work[k] = -1;
  return o;
}

/// A thread's view of the work order: its slots' particles from LayerArrays::work, but for its
/// first slot's, which it keeps from the order's last making (layer_run_to): the phases then
/// begin with the particle's own loads, not with a load of the order first.
struct WorkOrder {
  const int* work;
  long n;      ///< slots in use
  long first;  ///< this thread's first item in the executor's phases
  long first_particle;
  BUBBLY_HD long particle(long slot) const { return slot == first ? first_particle : work[slot]; }
  /// What a thread whose first item is `thread_first` keeps of the order as it is now (at a
  /// launch's start, and after each making of it).
  BUBBLY_HD static WorkOrder of(const LayerArrays& A, long thread_first) {
    const long n = A.s->n_work;
    return {A.work, n, thread_first, thread_first < n ? A.work[thread_first] : -1};
  }
};

/// The largest of init and f(i) over the items first, first + stride, ... below n (one
/// executor thread's share), NaN values skipped as std::max(m, x) skips them.
template <class F>
BUBBLY_HD double max_over(long first, long stride, long n, double init, F&& f) {
  double m = init;
  for (long i = first; i < n; i += stride) {
    const double x = f(i);
    if (m < x) m = x;
  }
  return m;
}

/// Words of global memory the grid executor's reductions take turns in (three pairs).
inline constexpr int grid_reduction_slots = 6;

/// Two values reduced together, each to its largest (max_pair), for one barrier: a minimum
/// is the negated maximum of the negated values, exactly, and a flag is a 0 or 1.
struct MaxPair {
  double a, b;
};

/// The larger of m and x in each value, NaN values of x skipped as std::max(m, x) skips them.
BUBBLY_HD inline void raise_pair(MaxPair& m, const MaxPair& x) {
  if (m.a < x.a) m.a = x.a;
  if (m.b < x.b) m.b = x.b;
}

/// max_pair's share of one executor thread (max_over for two values).
template <class F>
BUBBLY_HD MaxPair max_pair_over(long first, long stride, long n, MaxPair init, F&& f) {
  MaxPair m = init;
  for (long i = first; i < n; i += stride) raise_pair(m, f(i));
  return m;
}

/// The host executor: every phase a plain loop, in index order. An executor provides
/// for_each (a phase over n items, then a barrier), any / max (the same, reduced; the
/// result is the same for every thread), max_pair (two maxima at once), serial (one thread, then a
/// barrier), lead (one thread, no barrier: for writes that no other thread reads before the next
/// barrier), pass (each thread's share of n items, no barrier: for work on items that the next
/// phase gives the same thread and that nothing else reads before that phase's barrier), count (the
/// bubble counters, kept per thread and added into the totals by flush), the atomics increment and
/// lower, and begin_step (a step begins: the device executors' phase timing). Every operation but
/// lead ends in a barrier, so none needs one before it: a device step costs one barrier per phase,
/// and the phases below avoid the ones they can (a grid-wide barrier costs microseconds). serial
/// and lead run on one and the same thread, which sees what it wrote in either without a barrier
/// (the wall list's count, the outer surface's sums).
struct HostExec {
  unsigned long long counts[layer_stat_count] = {};
  /// The barriers a device executor would have taken (each operation but lead ends in one):
  /// what a step costs in synchronisations, counted where CI can see it.
  unsigned long long barriers = 0;
  /// The bubbles' critical path: in each phase that stepped bubbles, the most right-hand
  /// sides any one particle took, summed over those phases (bubble_phases). A device phase
  /// lasts as long as its slowest thread, so on a small scene the bubbles cost this many
  /// right-hand sides in a row, not the total's share of one thread.
  unsigned long long critical_rhs = 0, bubble_phases = 0;
  unsigned long long phase_rhs = 0;  ///< the current phase's most, so far
  /// The same for the foam's closure, an iteration (foam_equilibrium): in each phase that
  /// closed a foam particle, the most evaluations one closure took, summed over those phases
  /// (foam_phases).
  unsigned long long critical_foam = 0, foam_phases = 0;
  unsigned long long phase_foam = 0;
  void end_phase() {
    ++barriers;
    if (phase_rhs > 0) critical_rhs += phase_rhs, ++bubble_phases;
    if (phase_foam > 0) critical_foam += phase_foam, ++foam_phases;
    phase_rhs = phase_foam = 0;
  }
  void closure_evaluations(int k) {
    if (static_cast<unsigned long long>(k) > phase_foam)
      phase_foam = static_cast<unsigned long long>(k);
  }
  template <class F>
  void for_each(long n, F&& f) {
    for (long i = 0; i < n; ++i) f(i);
    end_phase();
  }
  template <class F>
  bool any(long n, F&& f) {
    bool r = false;
    for (long i = 0; i < n; ++i) r = f(i) || r;
    end_phase();
    return r;
  }
  /// max(init, f(0), ..., f(n-1)), NaN values skipped as std::max(m, x) skips them.
  template <class F>
  double max(long n, double init, F&& f) {
    const double m = max_over(0, 1, n, init, f);
    end_phase();
    return m;
  }
  template <class F>
  MaxPair max_pair(long n, MaxPair init, F&& f) {
    const MaxPair m = max_pair_over(0, 1, n, init, f);
    end_phase();
    return m;
  }
  template <class F>
  void serial(F&& f) {
    f();
    end_phase();
  }
  template <class F>
  void lead(F&& f) {
    f();
  }
  template <class F>
  void pass(long n, F&& f) {
    for (long i = 0; i < n; ++i) f(i);
  }
  void count(int slot, long long v) {
    const auto u = static_cast<unsigned long long>(v);
    counts[slot] += u;
    if (slot == layer_rhs && u > phase_rhs) phase_rhs = u;
  }
  /// The counters kept, and set back to what was kept (a phase taken again).
  unsigned long long kept[layer_stat_count] = {};
  void keep_counts() {
    for (int k = 0; k < layer_stat_count; ++k) kept[k] = counts[k];
  }
  void restore_counts() {
    for (int k = 0; k < layer_stat_count; ++k) counts[k] = kept[k];
  }
  void flush(unsigned long long* totals) {
    for (int k = 0; k < layer_stat_count; ++k) totals[k] += counts[k], counts[k] = 0;
    end_phase();
  }
  unsigned long long increment(unsigned long long* counter) { return (*counter)++; }
  void lower(int* slot, int v) {
    if (v < *slot) *slot = v;
  }
  void begin_step() {}                    // the device executors' phase timing
  static long first_item() { return 0; }  // the first of the items this thread takes
};

namespace detail {

/// The cell of position x in the frame of origin, 1/width and dims cells (the CPU's
/// CellList<1>'s), the ends clamped.
BUBBLY_HD inline long cell_of(double x, double origin, double inv_cell, long dims) {
  const long c = static_cast<long>((x - origin) * inv_cell);
  return c < 0 ? 0 : c > dims - 1 ? dims - 1 : c;
}

/// The cell list's frame (CellList<1>::build's): origin at the lowest particle, cells one
/// support wide, as many as reach the highest.
struct CellFrame {
  double origin, inv_cell, x_hi;
  long dims;
  BUBBLY_HD int cell(double x) const {
    return static_cast<int>(cell_of(x, origin, inv_cell, dims));
  }
};

/// Sorted positions [b, e) of the candidates of particle i (at sorted position s, in cell c):
/// the cells around its own, in the order of the sort by (cell, index), as the CPU's cell
/// list gives them; cell(j) is particle j's cell.
template <class Cell>
BUBBLY_HD void candidate_range(const LayerArrays& A, long n, long s, int c, Cell&& cell, long& b,
                               long& e) {
  b = s;
  while (b > 0 && cell(A.by_cell[b - 1]) >= c - 1) --b;
  e = s + 1;
  while (e < n && cell(A.by_cell[e]) <= c + 1) ++e;
}

/// Whether a precedes b in the order by (cell, index).
BUBBLY_HD inline bool cell_order_before(int ca, int a, int cb, int b) {
  return ca < cb || (ca == cb && a < b);
}

/// Odd-even transposition passes until `order` is sorted by less(a, b) (strict), for an order
/// found unsorted: from the last step's order it is usually one pass. Adjacent swaps of
/// strictly unordered pairs keep equal keys in their previous order, so the result is the
/// stable sort of the previous order, as the CPU's insertion sort gives it.
template <class Exec, class Less>
BUBBLY_HD void transposition_passes(Exec& ex, int* order, long n, Less less) {
  while (true) {
    bool swapped = false;
    for (int parity = 0; parity < 2; ++parity)
      swapped = ex.any((n - parity) / 2, [&](long k) {
        const long a = 2 * k + parity, b = a + 1;
        if (!less(order[b], order[a])) return false;
        const int t = order[a];
        order[a] = order[b];
        order[b] = t;
        return true;
      }) || swapped;
    if (!swapped) break;
  }
}

/// The same from any order: one check, which is all a sorted order costs.
template <class Exec, class Less>
BUBBLY_HD void transposition_sort(Exec& ex, int* order, long n, Less less) {
  if (ex.any(n - 1, [&](long s) { return less(order[s + 1], order[s]); }))
    transposition_passes(ex, order, n, less);
}

}  // namespace detail

/// Particle i's closure point q, stored, its foam evaluations to the executor (HostExec's
/// critical path of the closures).
template <class Exec>
BUBBLY_HD BUBBLY_INLINED_IN_KERNEL void layer_store_closure(Exec& ex, const LayerArrays& A, long i,
                                                            const ThreeStagePoint& q) {
  ex.closure_evaluations(q.evaluations);
  A.K[i] = q.K;
  A.p[i] = q.p;
  A.c[i] = q.c;
  A.p_gas[i] = q.p_gas;
}

/// The closure of particle i at its state (ThreeStageClosure::evaluate_one).
template <class Exec, class Kernel, class Medium>
BUBBLY_HD BUBBLY_INLINED_IN_KERNEL void layer_closure(Exec& ex, const LayerModel<Kernel, Medium>& M,
                                                      const LayerArrays& A, long i) {
  layer_store_closure(ex, A, i,
                      three_stage_point(M.law, A.stage[i], A.rho[i], A.R[i], A.p[i], A.K[i]));
}

/// The ring rate of a bubble (bubble_ring_rate) at a particle's state if it bounds the step: a
/// stage-1 particle where the bound is on; else 0. The gas pressure at R is the closure's
/// (layer_bubble says why it is current): the Jacobian takes it from the reference, where the
/// series is 1 to the bit, not by a power.
template <class Kernel, class Medium>
BUBBLY_HD BUBBLY_INLINED_IN_KERNEL double ring_rate_at(const LayerModel<Kernel, Medium>& M,
                                                       double stage, double rho, double R,
                                                       double Rdot, double p_gas) {
  if (!(M.ring_phase > 0.0) || stage != stage_bubbly) return 0.0;
  return bubble_ring_rate(M.law.medium.at_density(rho).about(R, p_gas), R, Rdot);
}

/// The same for particle i at its stored state.
template <class Kernel, class Medium>
BUBBLY_HD BUBBLY_INLINED_IN_KERNEL double layer_ring_rate(const LayerModel<Kernel, Medium>& M,
                                                          const LayerArrays& A, long i) {
  if (!(M.ring_phase > 0.0) || A.stage[i] != stage_bubbly) return 0.0;
  return ring_rate_at(M, stage_bubbly, A.rho[i], A.R[i], A.Rdot[i], A.p_gas[i]);
}

/// A stage change of particle i at time t (GasPhaseOperator::switch_stage), recorded.
template <class Exec, class Kernel, class Medium>
BUBBLY_HD BUBBLY_INLINED_IN_KERNEL void layer_switch_stage(Exec& ex,
                                                           const LayerModel<Kernel, Medium>& M,
                                                           const LayerArrays& A, long i, double to,
                                                           double t, long step, int loop) {
  const double from = A.stage[i], K_before = A.K[i], p_before = A.p[i];
  A.stage[i] = to;
  A.s->stage_change_step = step;  // every writer writes the same; read after the step's end
  if (to == stage_lone) {
    A.K3[i] = A.K[i];
    A.t3[i] = t;
  }
  if (to == stage_foam) A.entered[i] = 1;
  layer_closure(ex, M, A, i);
  const unsigned long long slot = ex.increment(&A.s->event_count);
  if (slot < static_cast<unsigned long long>(A.event_capacity))
    A.events[slot] = {step,     loop,  static_cast<int>(i), t, from, to, K_before, A.K[i],
                      p_before, A.p[i]};
}

/// What a particle's bubble step reads of its own state.
struct BubbleStart {
  double stage, rho, R, Rdot, h, p_gas;
};
/// Every load the step needs, issued together before the stage decides whether it is taken
/// (each particle has all of them): one wait for memory instead of four in a row, which the
/// compiler left behind the stage's test and the density's divisions.
BUBBLY_HD BUBBLY_INLINED_IN_KERNEL BubbleStart layer_bubble_start(const LayerArrays& A, long i) {
  return {A.stage[i], A.rho[i], A.R[i], A.Rdot[i], A.h_bubble[i], A.p_gas[i]};
}

/// The bubble step of particle i over [t, t + dt] (GasPhaseOperator::advance) from its state
/// `b`: a stage-1 particle's rho-frozen system integrated by Method, stage-3 K by its law
/// (stored, and into K). A failure is recorded for layer_bubble_failure to report. Returns the
/// radius it leaves.
template <class Method, class Exec, class Kernel, class Medium>
BUBBLY_HD BUBBLY_INLINED_IN_KERNEL double layer_bubble_from(Exec& ex,
                                                            const LayerModel<Kernel, Medium>& M,
                                                            const LayerArrays& A, long i,
                                                            const BubbleStart& b, double& K,
                                                            double t, double dt) {
  static_assert(Medium::size == 2, "the layer carries (R, R') per particle");
  if (b.stage == stage_bubbly) {
    // Its gas pressure taken about the step's first radius, as the CPU's batch takes it, with
    // the closure's p_g there rather than a power of its own: every bubble step starts from
    // the radius of the particle's last closure (the end of the last step's, or the one after
    // the first half-step, in every splitting and integrator; a run's first from the host's
    // fields, the CPU's closure), whose p_g is the power about() would take, to the bit.
    // tests/test_resident_layer.cpp holds the layer to the CPU's bits.
    const Medium sys = M.law.medium.at_density(b.rho).about(b.R, b.p_gas);
    double y[Medium::size] = {b.R, b.Rdot};
    double h = b.h;
    ode::Stats st;
    const ode::Outcome o = Method::integrate(sys, t, t + dt, y, h, M.tol, M.ctl, st);
    A.R[i] = y[0];
    A.Rdot[i] = y[1];
    A.h_bubble[i] = h;
    ex.count(layer_steps, st.steps);
    ex.count(layer_rejected, st.rejected);
    ex.count(layer_rhs, st.rhs_evals);
    ex.count(layer_jac, st.jac_evals);
    ex.count(layer_lu, st.lu_decompositions);
    ex.count(layer_newton, st.newton_iterations);
    if (o.status != ode::Status::ok) {
      A.bubble_t[i] = o.t;
      A.bubble_status[i] = static_cast<int>(o.status);
      ex.lower(&A.s->bubble_failed, static_cast<int>(i));
    }
    return y[0];
  }
  if (b.stage == stage_lone) {
    // Stage 3: K by its law, exactly (not integrated), from the moment the stage began.
    K = stage3_concentration(M.hyperbolic, A.K3[i], A.Kdot[i], t + dt - A.t3[i], M.k_cap);
    A.K[i] = K;
  }
  return b.R;
}

/// The same from the particle's stored state.
template <class Method, class Exec, class Kernel, class Medium>
BUBBLY_HD BUBBLY_INLINED_IN_KERNEL void layer_bubble(Exec& ex, const LayerModel<Kernel, Medium>& M,
                                                     const LayerArrays& A, long i, double t,
                                                     double dt) {
  double K = 0.0;
  layer_bubble_from<Method>(ex, M, A, i, layer_bubble_start(A, i), K, t, dt);
}

/// After the barrier that ends a phase of bubble steps: whether a bubble failed (the same in
/// every thread), which ends the run (BubbleBatch::advance), the lowest index reported. The
/// barrier has made the lowest index final; no thread lowers it again before the next bubble
/// phase, several barriers on.
template <class Exec, class Kernel, class Medium>
BUBBLY_HD BUBBLY_INLINED_IN_KERNEL bool layer_bubble_failure(Exec& ex,
                                                             const LayerModel<Kernel, Medium>& M,
                                                             const LayerArrays& A) {
  const int failed = A.s->bubble_failed;
  if (failed >= static_cast<int>(M.n)) return false;
  ex.lead([&] {
    if (A.s->failure != failure_none) return;
    A.s->failure = failure_bubble;
    A.s->failure_particle = failed;
    A.s->failure_t = A.bubble_t[failed];
    A.s->failure_status = A.bubble_status[failed];
  });
  return true;
}

/// The bubble step of every particle over [t, t + dt], one phase; whether a bubble failed.
template <class Method, class Exec, class Kernel, class Medium>
BUBBLY_HD BUBBLY_INLINED_IN_KERNEL bool layer_bubbles(Exec& ex, const LayerModel<Kernel, Medium>& M,
                                                      const LayerArrays& A, double t, double dt) {
  ex.for_each(M.n, [&](long i) { layer_bubble<Method>(ex, M, A, i, t, dt); });
  return layer_bubble_failure(ex, M, A);
}

/// The extremes of x taken in the phase that moves the particles (or their own phase), as
/// max_pair gives them: {max of -x, max of x}, from -inf.
BUBBLY_HD inline MaxPair no_positions() { return {-INFINITY, -INFINITY}; }

/// P/rho^2 and 1/rho^2 of particle i, of density rho and pressure p, for a momentum sweep.
template <class Kernel, class Medium>
BUBBLY_HD BUBBLY_INLINED_IN_KERNEL void layer_store_sweep_pressure(
    const LayerModel<Kernel, Medium>& M, const LayerArrays& A, long i, double rho, double p) {
  const double inv_rho2 = 1.0 / (rho * rho);
  A.pr2[i] = (p - M.pressure_reference) * inv_rho2;
  A.inv_rho2[i] = inv_rho2;
}

/// The pressure of particle i at its state for a momentum sweep (SphHydro::prepare_momentum):
/// the closure and P/rho^2; returns its signal speed.
template <class Exec, class Kernel, class Medium>
BUBBLY_HD BUBBLY_INLINED_IN_KERNEL double layer_prepare_one(Exec& ex,
                                                            const LayerModel<Kernel, Medium>& M,
                                                            const LayerArrays& A, long i) {
  layer_closure(ex, M, A, i);
  layer_store_sweep_pressure(M, A, i, A.rho[i], A.p[i]);
  return A.c[i];
}

/// The cell list's frame for positions whose extremes `x_range` are given ({max of -x, max of
/// x}, as max_pair gives them). Every thread has x_range, so every thread works it out.
template <class Kernel, class Medium>
BUBBLY_HD BUBBLY_INLINED_IN_KERNEL detail::CellFrame cell_frame(const LayerModel<Kernel, Medium>& M,
                                                                const LayerArrays& A,
                                                                MaxPair x_range) {
  // min and max from x[0], as std::min and std::max over the positions take them (a NaN
  // x[0] stays; other NaN values are skipped).
  double lo = A.x[0], hi = A.x[0];
  if (-x_range.a < lo) lo = -x_range.a;
  if (hi < x_range.b) hi = x_range.b;
  const double inv_cell = 1.0 / M.radius;
  return {lo, inv_cell, hi, static_cast<long>(std::floor((hi - lo) * inv_cell)) + 1};
}

/// After a sweep that found the last order by (cell, index) no longer sorted (each particle's
/// cell in A.cell): the order sorted again and the places in it (slot, its inverse).
template <class Exec>
BUBBLY_HD BUBBLY_INLINED_IN_KERNEL void layer_sort_cells(Exec& ex, const LayerArrays& A, long n) {
  detail::transposition_passes(ex, A.by_cell, n, [&](int a, int b) {
    return detail::cell_order_before(A.cell[a], a, A.cell[b], b);
  });
  ex.for_each(n, [&](long s) { A.slot[A.by_cell[s]] = static_cast<int>(s); });
}

/// The cell list of the current positions (CellList<1>::build), whose extremes `x_range`
/// are given: the frame, each particle's cell, the particles sorted by (cell, index) and each
/// one's place in that order; and, for a momentum sweep (Prepare), in the phase that bins
/// them, the pressure for the sweep (layer_prepare_one) and the fastest signal speed. (A
/// continuity sweep reads no pressure, and the CPU evaluates none for it: the foam's closure
/// is an iteration from its last value, so an extra evaluation would show in the last bits.)
/// The predictor-corrector's step takes the pressure in the predictor's phase and the binning
/// in the sweep's instead (layer_predict): this is the Verlet step's and a run's first sweep's.
template <bool Prepare = true, class Exec, class Kernel, class Medium>
BUBBLY_HD BUBBLY_INLINED_IN_KERNEL detail::CellFrame layer_cells(
    Exec& ex, const LayerModel<Kernel, Medium>& M, const LayerArrays& A, MaxPair x_range) {
  const long n = M.n;
  const detail::CellFrame f = cell_frame(M, A, x_range);
  // Each particle's cell, and in the same phase whether the last order is still sorted:
  // the item at sorted position s works out its successor's cell itself rather than read it.
  const MaxPair r = ex.max_pair(n, {0.0, 0.0}, [&](long s) {
    const int i = A.by_cell[s], ci = f.cell(A.x[i]);
    A.cell[i] = ci;
    double c = 0.0;
    if constexpr (Prepare) c = layer_prepare_one(ex, M, A, i);
    const int j = s + 1 < n ? A.by_cell[s + 1] : -1;
    return MaxPair{j >= 0 && detail::cell_order_before(f.cell(A.x[j]), j, ci, i) ? 1.0 : 0.0, c};
  });
  if constexpr (Prepare) ex.lead([&] { A.s->c_max = r.b; });
  // Sorted, the order and the places in it (slot, kept its inverse) stand as they are.
  if (r.a != 0.0) layer_sort_cells(ex, A, n);
  return f;
}

/// The momentum and / or continuity sweep with the wall, and for momentum the outer surface
/// (SphHydro::sweep<Momentum, Continuity>), over the cell list of frame f in the last order by
/// (cell, index), each particle's cell worked out from its position where it is needed, in its
/// parts: the wall list's count (count_near, by the lead, before the sums), each particle's
/// sums (pair_sums, reduced to the bound's maxima by the caller's phase) and the boundary sums
/// (finish, by the lead, after that phase's barrier). layer_sweep takes them in one phase;
/// the predictor-corrector's step takes the sums in the phase of its corrector (layer_run_to).
/// A continuity sweep leaves the accelerations, the neighbour counts, the bound's mu and the
/// boundary forces as the last momentum sweep left them; a momentum sweep leaves the density
/// rates, and takes the fastest signal speed with its bound's mu.
///
/// CheckOrder: the order is the last step's, not yet checked against these positions. Each
/// particle keeps its cell (A.cell) and the item at its sorted position checks its successor;
/// any item out of order lowers A.s->order_kept, and the caller sorts and sweeps again.
template <bool Momentum, bool Continuity, bool CheckOrder, class Exec, class Kernel, class Medium>
struct LayerSweep {
  Exec& ex;
  const LayerModel<Kernel, Medium>& M;
  const LayerArrays& A;
  const detail::CellFrame& frame;

  BUBBLY_HD BUBBLY_INLINED_IN_KERNEL int cell(int j) const { return frame.cell(A.x[j]); }
  /// The mirror wall takes the particles within the kernel's reach of x = 0 in the cell
  /// list's order (CellList::for_each_below): the particles of the cells up to `reach`, in
  /// sorted order, with x < radius. (x < radius puts a particle in a cell up to `reach`, so
  /// x < radius alone decides who is in the list.) f(list position, particle).
  template <class F>
  BUBBLY_HD BUBBLY_INLINED_IN_KERNEL void for_each_near(F&& f) const {
    long reach = static_cast<long>((M.radius - frame.origin) * frame.inv_cell);
    if (reach > frame.dims - 1) reach = frame.dims - 1;
    if (reach < 0) return;
    int k = 0;
    for (long s = 0; s < M.n && cell(A.by_cell[s]) <= reach; ++s) {
      const int j = A.by_cell[s];
      if (A.x[j] < M.radius) f(k++, j);
    }
  }
  /// The wall list's length, by the lead before the sums (finish reads it).
  BUBBLY_HD BUBBLY_INLINED_IN_KERNEL void count_near() const {
    if constexpr (Momentum) {
      int count = 0;
      for_each_near([&](int, int) { ++count; });
      A.s->near_count = count;
    }
  }
  /// Particle i's sums over its pairs and images: its rates, and {its pairs' largest mu, its
  /// signal speed} for the bound. The ambient on the outer boundary
  /// (SphHydro::outer_surface_sweep) acts on the particles within the kernel's reach of the
  /// outermost one: each sums its own over the same pairs, in the same loop (the free end's
  /// warp would otherwise walk its candidates twice, and the sweep waits for it), adds it
  /// after its pairs and its images as the CPU adds them, and lists itself for the sums, its
  /// place in the list taken first so that the atomic's latency passes under the loop.
  BUBBLY_HD BUBBLY_INLINED_IN_KERNEL MaxPair pair_sums(long il) const {
    const PairSums r = sums(il);
    return MaxPair{r.mu, r.c};
  }
  /// The same with the rates it stores (acc and drho, each 0 where not swept), for a caller
  /// that goes on with them on the same thread.
  struct PairSums {
    double mu, c, acc, drho;
  };
  BUBBLY_HD BUBBLY_INLINED_IN_KERNEL PairSums sums(long il) const {
    const long n = M.n;
    const auto& rule = M.pair;
    const double reach_lo = frame.x_hi - M.radius;
    const int i = static_cast<int>(il);
    double a[1] = {0.0}, drho = 0.0, mu = 0.0, amb[1] = {0.0};
    const double xi = A.x[i], vi = A.v[i];
    const SphSelf si{A.rho[i], A.pr2[i], A.c[i]};
    const bool outer = Momentum && M.outer_only && xi >= reach_lo;
    unsigned long long outer_place = 0;
    double inv_rho2_i = 0.0;
    if (outer) {
      outer_place = ex.increment(&A.s->outer_count);
      inv_rho2_i = A.inv_rho2[i];
    }
    int count = 0;
    const long slot = A.slot[i];
    const int ci = frame.cell(xi);
    if constexpr (CheckOrder) {
      A.cell[i] = ci;
      if (slot + 1 < n) {
        const int j = A.by_cell[slot + 1];
        if (detail::cell_order_before(cell(j), j, ci, i)) ex.lower(&A.s->order_kept, 0);
      }
    }
    long b, e;
    detail::candidate_range(
        A, n, slot, ci, [&](int j) { return cell(j); }, b, e);
    for (long s = b; s < e; ++s) {
      const int j = A.by_cell[s];
      const double dx[1] = {xi - A.x[j]};
      const double r2 = dx[0] * dx[0];
      if (r2 >= rule.r2max || j == i) continue;
      ++count;
      const double dv[1] = {vi - A.v[j]}, mj = A.m[j];
      // The outer particle's term of the ambient takes the pair's gradient too (taken once),
      // and its load goes with the pair's.
      const double inv_rho2_j = outer ? A.inv_rho2[j] : 0.0;
      double grad[1];
      rule.gradient(dx, r2, grad);
      sph_pair_rates_at<Momentum, Continuity>(rule, si, dx, dv, r2, grad, mj, A.rho[j], A.pr2[j],
                                              A.c[j], a, drho, mu);
      if (outer) ambient_surface_pair_at<1>(M.p_ambient, mj, inv_rho2_i, inv_rho2_j, grad, amb);
    }
    double acc = a[0];
    if (xi < M.radius) {
      // A wall particle: its pull from the images of the wall particles, added after its
      // own pairs, as the CPU adds them.
      double aw[1] = {0.0}, drho_w = 0.0, mirror_mu = 0.0;
      int k_self = 0;
      for_each_near([&](int k, int j) {
        if (j == i) k_self = k;
        const double dx[1] = {xi - mirror_component(0, A.x[j])};
        const double dv[1] = {vi - mirror_component(0, A.v[j])};
        const double r2 = dx[0] * dx[0];
        if (r2 >= rule.r2max) return;
        ++count;
        // The bound is taken over the layer's own pairs (the mirror pairs are left out).
        sph_pair_rates<Momentum, Continuity>(rule, si, dx, dv, r2, A.m[j], A.rho[j], A.pr2[j],
                                             A.c[j], aw, drho_w, mirror_mu);
      });
      if constexpr (Momentum) {
        acc += aw[0];
        A.near_force[k_self] = A.m[i] * aw[0];
      }
      if constexpr (Continuity) drho += drho_w;
    }
    if constexpr (Momentum) {
      if (outer) {
        // Only the outermost particle itself can be lone and within reach of the end (and a
        // lone one summed no pair above).
        if (count == 0) amb[0] = lone_surface_acceleration(M.p_ambient, M.face, A.m[i], true);
        acc += amb[0];
        A.ambient_acc[i] = amb[0];
        // Its share of the ambient's power at the velocity the sweep saw, which the next
        // phase changes while the sums are taken.
        A.ambient_power[i] = A.m[i] * amb[0] * vi;
        A.outer[outer_place] = i;
      }
      A.acc[i] = acc;
      A.neighbours[i] = count;
    }
    if constexpr (Continuity) A.drho[i] = drho;
    return PairSums{mu, si.c, acc, drho};
  }
  /// The boundary sums by one thread, the lead, after the sums' barrier, without one of their
  /// own: they read what the sums wrote and no later phase changes (the listed particles'
  /// masses, ambient accelerations and power shares, the wall particles' forces), and only
  /// this thread reads what they write (the impulses, layer_add_impulses) before the step's
  /// end.
  BUBBLY_HD BUBBLY_INLINED_IN_KERNEL void finish(MaxPair bound) const {
    A.s->mu_max = bound.a;
    A.s->c_max = bound.b;
    double force = 0.0;
    for (int k = 0; k < A.s->near_count; ++k) force += A.near_force[k];
    A.s->wall_force = force;
    if (!M.outer_only) return;
    // The ambient's force and power summed in index order, as the CPU sums them: the list
    // (a few particles, in the order the threads took their places) sorted first.
    const auto k_outer = static_cast<long>(A.s->outer_count);
    for (long k = 1; k < k_outer; ++k)
      for (long q = k; q > 0 && A.outer[q] < A.outer[q - 1]; --q) {
        const int t = A.outer[q];
        A.outer[q] = A.outer[q - 1];
        A.outer[q - 1] = t;
      }
    double ambient_force = 0.0, power = 0.0;
    for (long k = 0; k < k_outer; ++k) {
      const int i = A.outer[k];
      power += A.ambient_power[i];
      ambient_force += A.m[i] * A.ambient_acc[i];
    }
    A.s->outer_count = 0;
    A.s->ambient_force = ambient_force;
    A.s->ambient_power = power;
    // The boundary impulses of the step are added by the same thread (layer_predict).
  }
};

/// The sweep of LayerSweep in one phase over the particles in index order.
template <bool Momentum = true, bool Continuity = true, bool CheckOrder = false, class Exec,
          class Kernel, class Medium>
BUBBLY_HD BUBBLY_INLINED_IN_KERNEL void layer_sweep(Exec& ex, const LayerModel<Kernel, Medium>& M,
                                                    const LayerArrays& A,
                                                    const detail::CellFrame& frame) {
  const LayerSweep<Momentum, Continuity, CheckOrder, Exec, Kernel, Medium> sweep{ex, M, A, frame};
  if constexpr (!Momentum) {
    ex.for_each(M.n, [&](long i) { sweep.pair_sums(i); });
    return;
  }
  ex.lead([&] { sweep.count_near(); });
  const MaxPair bound = ex.max_pair(M.n, {0.0, 0.0}, [&](long i) { return sweep.pair_sums(i); });
  ex.lead([&] { sweep.finish(bound); });
}

/// The extremes of x after f(i) has moved each particle (one phase).
template <class Exec, class Kernel, class Medium, class Move>
BUBBLY_HD BUBBLY_INLINED_IN_KERNEL MaxPair layer_move(Exec& ex, const LayerModel<Kernel, Medium>& M,
                                                      const LayerArrays& A, Move&& f) {
  return ex.max_pair(M.n, no_positions(), [&](long i) {
    f(i);
    return MaxPair{-A.x[i], A.x[i]};
  });
}

/// The boundary impulses and the ambient's work of a step of dt, by the thread that summed
/// the forces in the momentum sweep.
BUBBLY_HD inline void layer_add_impulses(LayerScalars& s, double dt) {
  s.impulse += dt * s.wall_force;
  s.ambient_impulse += dt * s.ambient_force;
  s.ambient_work += dt * s.ambient_power;
}

/// One velocity-Verlet step of the hydrodynamics (SphHydro::step_verlet): drift dt/2 (x and
/// rho), the momentum sweep at the midpoint with the velocity predicted by the last kick's
/// acceleration, kick dt, drift dt/2 of x, the continuity sweep at the end, drift dt/2 of rho;
/// after(i) run on each particle once its state is final (the second bubble half-step). Two cell
/// lists and two sweeps a step against the predictor-corrector's one of each: 9 barriers instead of
/// 4 (tests/test_resident_layer.cpp counts both), for a step that can be 3.3 times longer (cfl 1
/// against 0.3) at about the same error (docs/speed-accuracy.md). Returns whether any
/// particle's end state is inadmissible (every thread has the answer).
template <class Exec, class Kernel, class Medium, class After>
BUBBLY_HD BUBBLY_INLINED_IN_KERNEL bool layer_hydro_verlet(Exec& ex,
                                                           const LayerModel<Kernel, Medium>& M,
                                                           const LayerArrays& A, double dt,
                                                           After&& after) {
  const long n = M.n;
  const double half = 0.5 * dt;
  if (!A.s->have_rates) {
    layer_sweep<false, true>(ex, M, A,
                             layer_cells<false>(ex, M, A, layer_move(ex, M, A, [](long) {})));
    ex.lead([&] { A.s->have_rates = 1; });
  }
  layer_sweep<true, false>(ex, M, A, layer_cells<true>(ex, M, A, layer_move(ex, M, A, [&](long i) {
                                                         A.x[i] += half * A.v[i];
                                                         A.rho[i] += half * A.drho[i];
                                                         A.v0[i] = A.v[i];
                                                         A.v[i] += half * A.acc[i];
                                                       })));
  ex.lead([&] { layer_add_impulses(*A.s, dt); });
  layer_sweep<false, true>(ex, M, A, layer_cells<false>(ex, M, A, layer_move(ex, M, A, [&](long i) {
                                                          A.v[i] = A.v0[i] + dt * A.acc[i];
                                                          A.x[i] += half * A.v[i];
                                                        })));
  return ex.any(n, [&](long i) {
    A.rho[i] += half * A.drho[i];
    const bool bad = !sph_admissible(A.rho[i], A.v[i]);
    after(i);
    return bad;
  });
}

/// The layer as the predictor-corrector's sweep sees it: the midpoint's x, v and rho in place
/// of the state's, every other array the same.
BUBBLY_HD inline LayerArrays midpoint_view(const LayerArrays& A) {
  LayerArrays mid = A;
  mid.x = A.x_mid;
  mid.v = A.v_mid;
  mid.rho = A.rho_mid;
  return mid;
}

/// The predictor-corrector's step of the hydrodynamics (SphHydro::step_predictor_corrector) in
/// its parts, which layer_run_to takes in two phases with the bubble steps: the predictor of
/// one particle (layer_close_in_phase, in the first bubble step's phase), the sweep at the
/// midpoint (LayerSweep::pair_sums) and the corrector (layer_correct), both in the second
/// bubble step's phase, and the boundary impulses. The predictor's phase also takes each
/// particle's pressure for the sweep at the midpoint (layer_close_in_phase: the closure reads
/// the particle's own state alone), and the sweep bins the particles itself: it works out each
/// one's cell from its position where it needs it, sweeps in the last step's order by (cell,
/// index) and checks that order on the way; where it no longer holds (the seed's first 0.2 ms
/// never broke it), the order is sorted and that phase taken again. The CPU builds its cell
/// list and evaluates the closure before it sweeps, which comes to the same arithmetic.
///
/// A run's first step sweeps first, at the start state (layer_first_rates), after its bubble
/// steps.
template <class Exec, class Kernel, class Medium>
BUBBLY_HD BUBBLY_INLINED_IN_KERNEL void layer_first_rates(Exec& ex,
                                                          const LayerModel<Kernel, Medium>& M,
                                                          const LayerArrays& A) {
  layer_sweep(ex, M, A, layer_cells(ex, M, A, layer_move(ex, M, A, [](long) {})));
  ex.lead([&] { A.s->have_rates = 1; });
}

/// What layer_close_in_phase reads of a particle's own state besides its bubble's.
struct ClosureStart {
  double x, v, acc, drho, K, p, c;
};
BUBBLY_HD BUBBLY_INLINED_IN_KERNEL ClosureStart layer_closure_start(const LayerArrays& A, long i) {
  return {A.x[i], A.v[i], A.acc[i], A.drho[i], A.K[i], A.p[i], A.c[i]};
}

/// The end of particle i's work in a phase of the predictor-corrector (layer_run_to), with the
/// phase's closure, at one call site for both phases: the device keeps the loop over the two
/// rolled, and so one copy of the closure, the foam's iteration with it, on the step's path.
/// - Phase 0: the predictor over a half-step `half`, with the closure at the midpoint. The
///   midpoint goes into its own arrays (midpoint_view), x, v and rho keep the start and x0,
///   v0 and rho0 a copy of it, and the closure's values before it are kept for undoing it
///   where a bubble of the phase failed (layer_predicted). Returns {-x, x} at the midpoint.
/// - Phase 1, after the corrector and the second bubble step: a stage-2 particle's closure at
///   the end state, kept apart (K_end, ...) for the closure's pass to store. It reads the
///   particle's own end state alone (a foam particle's bubble step changes nothing), and here
///   its warp, which holds no bubbles (layer_work_order), waits for the bubble warps' second
///   half-step, whereas in the closure's pass the foam's iteration (foam_equilibrium) made
///   every warp wait for it. Where a bubble of this phase fails, the run stops before the
///   pass, as the CPU stops before its closure; where the phase is taken again (the sweep's
///   order broke), so is this, from the same start (A.p and A.K are written by the pass
///   alone). Returns {mu, c}, c the midpoint's signal speed, which this leaves.
/// The particle's state comes from the phase's start (`b`, `own`), with b.rho the density the
/// closure's phase starts from (the step's start in phase 0, the corrector's end in phase 1),
/// and R and K those its bubble step left.
template <class Exec, class Kernel, class Medium>
BUBBLY_HD BUBBLY_INLINED_IN_KERNEL MaxPair layer_close_in_phase(
    Exec& ex, const LayerModel<Kernel, Medium>& M, const LayerArrays& A, long i, int phase,
    double half, double mu, const BubbleStart& b, double R, double K, const ClosureStart& own) {
  const double stage = b.stage, c = own.c;
  double rho = b.rho;
  double x = 0.0;
  if (phase == 0) {
    double v = own.v, x_start, v_start;
    x = own.x;
    midpoint_predict(x, v, x_start, v_start, own.acc, half);
    A.x0[i] = x_start;
    A.v0[i] = v_start;
    A.x_mid[i] = x;
    A.v_mid[i] = v;
    A.rho0[i] = rho;
    rho = rho + half * own.drho;
    A.rho_mid[i] = rho;
  }
  if (phase == 0 || stage == stage_foam) {
    const ThreeStagePoint q = three_stage_point(M.law, stage, rho, R, own.p, K);
    if (phase != 0) {
      ex.closure_evaluations(q.evaluations);
      A.K_end[i] = q.K;
      A.p_end[i] = q.p;
      A.c_end[i] = q.c;
      A.p_gas_end[i] = q.p_gas;
      return MaxPair{mu, c};
    }
    // The pressure for the sweep at the midpoint (layer_prepare_one's, from the values here).
    layer_store_closure(ex, A, i, q);
    layer_store_sweep_pressure(M, A, i, rho, q.p);
    A.K_start[i] = K;
    A.p_start[i] = own.p;
    A.c_start[i] = c;
    A.p_gas_start[i] = b.p_gas;
    return MaxPair{-x, x};
  }
  return MaxPair{mu, c};
}

/// After the predictor's phase: false where a bubble of it failed, the closure's values then
/// undone, so that the layer is at the state after the bubble steps, where the CPU stops
/// before its hydrodynamics (x, v and rho are the start's still).
template <class Exec, class Kernel, class Medium>
BUBBLY_HD BUBBLY_INLINED_IN_KERNEL bool layer_predicted(Exec& ex,
                                                        const LayerModel<Kernel, Medium>& M,
                                                        const LayerArrays& A) {
  if (!layer_bubble_failure(ex, M, A)) return true;
  ex.for_each(M.n, [&](long i) {
    A.K[i] = A.K_start[i];
    A.p[i] = A.p_start[i];
    A.c[i] = A.c_start[i];
    A.p_gas[i] = A.p_gas_start[i];
  });
  return false;
}

/// The predictor-corrector's start values of particle i (layer_close_in_phase's x0, v0, rho0).
struct CorrectorStart {
  double x0, v0, rho0;
};
BUBBLY_HD BUBBLY_INLINED_IN_KERNEL CorrectorStart layer_corrector_start(const LayerArrays& A,
                                                                        long i) {
  return {A.x0[i], A.v0[i], A.rho0[i]};
}

/// The predictor-corrector's corrector of particle i from its start values and its rates at
/// the midpoint; its end density, and in `admissible` whether its state is admissible.
BUBBLY_HD BUBBLY_INLINED_IN_KERNEL double layer_correct(const LayerArrays& A, long i,
                                                        const CorrectorStart& s, double acc,
                                                        double drho, double dt, bool& admissible) {
  double x = 0.0, v = 0.0;
  midpoint_correct(x, v, s.x0, s.v0, acc, dt, 0.5 * dt);
  const double rho = s.rho0 + dt * drho;
  A.x[i] = x;
  A.v[i] = v;
  A.rho[i] = rho;
  admissible = sph_admissible(rho, v);
  return rho;
}

/// After a complete step (GasPhaseOperator::finish_step at the new time t, step `step`): the
/// closure at the end state, stage 1 -> 2, the rate of K and its filter, stage 2 <-> 3.
/// Returns the bubbles' ring rate at the end state (bubble_ring_rate, the largest over the
/// stage-1 particles; 0 without the bound), for the next step's bound.
///
/// The CPU takes these as three loops over the particles; here one pass takes them all, one
/// barrier a step with or without foam. Each particle's stage 3 -> 2 test and ring rate read
/// its own state alone; a stage-2 particle's rate of K reads its nearest neighbours' end
/// positions, final since the corrector's barrier, in the last order by x, which the same pass
/// checks. Where that order broke (or there is none yet, or the rate is the continuity's), the
/// stage-2 particles take their rates after the barrier instead. A particle that came back to
/// stage 2 in the pass is marked (entered = 2) and not finished in it: its filter starts at the
/// next step, as on the CPU, where it was not in stage 2 when the loop came to it. With
/// `foam_closed_ahead` (the predictor-corrector's step) the stage-2 particles' closures were
/// taken in the corrector's phase (layer_close_in_phase), and the pass stores them.
template <class Exec, class Kernel, class Medium>
BUBBLY_HD BUBBLY_INLINED_IN_KERNEL double layer_finish_gas(Exec& ex,
                                                           const LayerModel<Kernel, Medium>& M,
                                                           const LayerArrays& A,
                                                           const WorkOrder& order, double t,
                                                           long step, bool foam_closed_ahead) {
  const long n = M.n;
  // The filter's weight (an exp and a division) only where there is foam to filter, from the
  // last time read here: the lead writes the new one after the first pass.
  const double t_last = A.s->t_last;
  // Where there is an order by x the pass finishes the stage-2 particles itself, their
  // nearest neighbours taken in that order, and checks it against the end positions
  // (position k and its successor): where it no longer holds, the order is sorted after the
  // barrier and those particles take their rates again.
  const bool by_x_checked = A.s->by_x_ready && !M.continuity_rate;
  const auto x_before = [&](int a, int b) { return A.x[a] < A.x[b]; };
  const double rho0 = M.law.medium.tait.rho0;
  // Stage-2 particle i's neighbours in the order by x at its place k (itself at an end).
  const auto below = [&](long i, long k) { return k > 0 ? A.by_x[k - 1] : static_cast<int>(i); };
  const auto above = [&](long i, long k) {
    return k + 1 < n ? A.by_x[k + 1] : static_cast<int>(i);
  };
  // Its cell rate from those neighbours, lo and hi.
  const auto rate_between = [&](long i, long k, int lo, int hi) {
    return cell_rate_between(A.K[i], A.x[i], A.v[i], k > 0, A.x[lo], A.v[lo], k + 1 < n, A.x[hi],
                             A.v[hi], true);
  };
  const auto cell_rate = [&](long i, long k) {
    return rate_between(i, k, below(i, k), above(i, k));
  };
  // A stage-2 particle with its rate of K: the filter, then stage 2 -> 3 if it is alone.
  const auto finish_foam = [&](long i, double rate, double weight) {
    A.Kdot[i] = filtered_rate(A.Kdot[i], rate, weight, A.entered[i] != 0);
    A.entered[i] = 0;
    const double next = neighbour_stage(stage_foam, A.neighbours[i], A.K[i]);
    if (next != stage_foam) layer_switch_stage(ex, M, A, i, next, t, step, 1);
  };
  // The pass's finish of a stage-2 particle, with what the fix-up after a broken order needs
  // to take it again: the filter's last value and whether it starts afresh.
  const auto finish_in_pass = [&](long i, long k, int lo, int hi) {
    const double rate = rate_between(i, k, lo, hi);
    A.rate[i] = rate;
    A.Kdot_before[i] = A.Kdot[i];
    A.foam_finished[i] = A.entered[i] != 0 ? 2 : 1;
    finish_foam(i, rate, rate_filter_weight(t - t_last, M.rate_window));
  };
  // The particles in the work order (layer_work_order). The reduction's first value: 2 where
  // the order by x broke, 1 where there is foam the pass could not finish (no order yet).
  const MaxPair first = ex.max_pair(order.n, {0.0, 0.0}, [&](long slot) {
    const bool broken = by_x_checked && slot + 1 < n && x_before(A.by_x[slot + 1], A.by_x[slot]);
    const double order_broke = broken ? 2.0 : 0.0;
    const long i = order.particle(slot);
    if (i < 0) return MaxPair{order_broke, 0.0};
    // The particle's own state, loaded together before the closure and reused after it (the
    // closure changes none of it but K, p, c and p_g): one wait for memory, not one before the
    // closure and more behind its stores for the stage tests and the ring rate.
    const int entered = A.entered[i], neighbours = A.neighbours[i];
    const double stage = A.stage[i], rho = A.rho[i], R = A.R[i], Rdot = A.Rdot[i];
    const double p_last = A.p[i], K_last = A.K[i];
    // A stage-2 particle's place in the order by x comes with its state, and its neighbours'
    // indices are asked for before its closure (an iteration), which their loads pass under.
    const long k = by_x_checked ? A.x_place[i] : 0;
    int lo = static_cast<int>(i), hi = static_cast<int>(i);
    if (by_x_checked && stage == stage_foam) {
      lo = below(i, k);
      hi = above(i, k);
    }
    if (by_x_checked) A.foam_finished[i] = 0;
    if (entered == 2) A.entered[i] = 1;  // came back at the last step: filter from now
    const ThreeStagePoint q =
        foam_closed_ahead && stage == stage_foam
            ? ThreeStagePoint{A.K_end[i], A.p_end[i], A.c_end[i], A.p_gas_end[i]}
            : three_stage_point(M.law, stage, rho, R, p_last, K_last);
    layer_store_closure(ex, A, i, q);
    const bool to_foam = leaves_bubbles(stage, q.K, M.K_switch);
    if (to_foam) layer_switch_stage(ex, M, A, i, stage_foam, t, step, 0);
    if (to_foam || stage == stage_foam) {
      if (!by_x_checked) return MaxPair{1.0, 0.0};
      if (to_foam) {  // not known before its closure
        lo = below(i, k);
        hi = above(i, k);
      }
      finish_in_pass(i, k, lo, hi);
      return MaxPair{order_broke, 0.0};
    }
    // A stage-1 particle stays (neighbour_stage changes stages 2 and 3 only); a stage-3 one
    // that meets a neighbour goes to stage 2, where it has no ring rate.
    const double next = neighbour_stage(stage, neighbours, q.K);
    if (next != stage) {
      layer_switch_stage(ex, M, A, i, next, t, step, 1);
      if (next == stage_foam) A.entered[i] = 2;
      return MaxPair{order_broke, 0.0};
    }
    return MaxPair{order_broke, ring_rate_at(M, stage, rho, R, Rdot, q.p_gas)};
  });
  ex.lead([&] { A.s->t_last = t; });  // read at the next step, after this one's barriers
  if (!(first.a > 0.0)) return first.b;
  const double weight = rate_filter_weight(t - t_last, M.rate_window);
  // The order's places in it (the inverse of by_x), for the next pass.
  const auto place = [&] {
    ex.for_each(n, [&](long k) { A.x_place[A.by_x[k]] = static_cast<int>(k); });
  };
  if (by_x_checked) {
    // The order broke: sorted again, and every particle the pass finished takes its rate
    // again, from the filter's value before it (its stage change, if any, did not depend on
    // the rate). The same arithmetic as a pass in the sorted order.
    detail::transposition_passes(ex, A.by_x, n, x_before);
    place();
    ex.for_each(n, [&](long k) {
      const int i = A.by_x[k];
      const int done = A.foam_finished[i];
      if (done == 0) return;
      const double rate = cell_rate(i, k);
      A.rate[i] = rate;
      A.Kdot[i] = filtered_rate(A.Kdot_before[i], rate, weight, done == 2);
    });
    return first.b;
  }
  auto in_pass = [&](long i) { return A.stage[i] == stage_foam && A.entered[i] != 2; };
  if (M.continuity_rate) {
    ex.for_each(n, [&](long i) {
      if (in_pass(i))
        finish_foam(i, continuity_concentration_rate(A.rho[i], A.drho[i], rho0), weight);
    });
    return first.b;
  }
  // The first foam: the order by x from the identity, sorted.
  ex.for_each(n, [&](long i) { A.by_x[i] = static_cast<int>(i); });
  ex.lead([&] { A.s->by_x_ready = 1; });
  detail::transposition_sort(ex, A.by_x, n, x_before);
  place();
  // The cell rates read the neighbours' x and v, which this pass does not change.
  ex.for_each(n, [&](long k) {
    const int i = A.by_x[k];
    if (!in_pass(i)) return;
    A.rate[i] = cell_rate(i, k);
    finish_foam(i, A.rate[i], weight);
  });
  return first.b;
}

/// The checks of SphHydro::finish_step: the first particle with a bad density, velocity or
/// position, where the step's reduction found one (`invalid`, which every thread has from the
/// reduction's answer, so nothing is stored for it).
template <class Exec, class Kernel, class Medium>
BUBBLY_HD BUBBLY_INLINED_IN_KERNEL void layer_check(Exec& ex, const LayerModel<Kernel, Medium>& M,
                                                    const LayerArrays& A, bool invalid) {
  if (!invalid) return;
  ex.serial([&] {
    for (long i = 0; i < M.n; ++i) {
      if (!(A.rho[i] > 0.0) || !std::isfinite(A.rho[i])) {
        A.s->failure = failure_density;
      } else if (!std::isfinite(A.v[i]) || !std::isfinite(A.x[i])) {
        A.s->failure = failure_velocity;
      } else {
        continue;
      }
      A.s->failure_particle = static_cast<int>(i);
      A.s->failure_t = A.s->t;
      A.s->failure_value = A.rho[i];
      break;
    }
  });
}

/// Steps from the clock in A.s until one lands on `target`, the step count reaches max_steps
/// (< 0: no limit), t reaches t_stop, a particle fails, or the event buffer may not hold
/// another step's events (stopped_for_events: drain it and call again). Strang splitting:
/// bubbles dt/2, hydrodynamics dt, bubbles dt/2 (Lie: bubbles dt, hydrodynamics dt).
///
/// A step takes 3 barriers (Strang, cell order unchanged, no foam): bubbles dt/2 with the
/// predictor, the pressure at the midpoint and the extremes of x (layer_close_in_phase); the
/// pair sweep with the binning, the wall and the outer surface (LayerSweep), with each
/// particle's corrector, bubbles dt/2 and a foam particle's closure at the end state (one
/// thread taking the boundary sums after it); closure with the
/// stage changes and the next step's ring rate (layer_finish_gas). Verlet takes 9
/// (layer_hydro_verlet), its first bubble step a phase of its own.
template <class Method, class Exec, class Kernel, class Medium>
BUBBLY_HD BUBBLY_INLINED_IN_KERNEL void layer_run_to(Exec& ex, const LayerModel<Kernel, Medium>& M,
                                                     const LayerArrays& A, double target,
                                                     double t_stop, long max_steps, StepRule rule) {
  ex.lead([&] { A.s->stopped_for_events = 0; });
  // The bubbles' ring rate at the current state (the bound, GasPhaseOperator::stable_step,
  // docs/stability.md): its own phase at a call's first step, then from the last step's end.
  double ring_rate = -1.0;
  WorkOrder order = WorkOrder::of(A, ex.first_item());
  while (true) {
    // The scalars the step's head reads, loaded together before the first test on them: each
    // was written before the barriers that ended the last step, and none changes before its
    // use here, so the head waits for one round trip to memory instead of one per test.
    const double t = A.s->t, c_max = A.s->c_max, mu_max = A.s->mu_max, last_dt = A.s->last_dt;
    const long steps = A.s->steps, stage_change_step = A.s->stage_change_step;
    const int failure = A.s->failure;
    const unsigned long long event_count = A.s->event_count;
    if (failure != failure_none || !(t < t_stop) || (max_steps >= 0 && steps >= max_steps)) break;
    if (event_count + 2 * static_cast<unsigned long long>(M.n) >
        static_cast<unsigned long long>(A.event_capacity)) {
      ex.lead([&] { A.s->stopped_for_events = 1; });
      break;
    }
    // A stage changed at the last step's end: the work order again. The condition holds for
    // every thread alike: stage_change_step is written only at a step's end, after barriers.
    if (stage_change_step == steps) {
      ex.serial([&] { A.s->n_work = layer_work_order(A.stage, M.n, A.work); });
      order = WorkOrder::of(A, ex.first_item());
    }
    ex.begin_step();
    double stable = sph_stable_step(M.cfl, M.pair.h, c_max, mu_max, M.pair.av);
    if (M.ring_phase > 0.0) {
      if (ring_rate < 0.0)
        ring_rate = ex.max(M.n, 0.0, [&](long i) { return layer_ring_rate(M, A, i); });
      if (ring_rate > 0.0 && std::isfinite(ring_rate))
        stable = std::fmin(stable, M.ring_phase / ring_rate);
    }
    const NextStep next = next_step(rule, stable, t, target, steps, last_dt);
    const double dt = next.dt, first_dt = M.strang ? 0.5 * dt : dt;
    bool invalid = false;
    if (M.verlet) {
      // Verlet's drift keeps no start values to go back to if a bubble fails: the first
      // bubble step is a phase of its own.
      if (layer_bubbles<Method>(ex, M, A, t, first_dt)) break;
      invalid = layer_hydro_verlet(ex, M, A, dt, [&](long i) {
        if (M.strang) layer_bubble<Method>(ex, M, A, i, t + 0.5 * dt, 0.5 * dt);
      });
      if (M.strang && layer_bubble_failure(ex, M, A)) break;
    } else {
      // The predictor-corrector, in two phases. Both bubble half-steps go through the one
      // call site of the phase below, a loop of two that the device compiler keeps rolled:
      // the kernel then holds one copy of the integrator on the step's path, not two (a small
      // scene's warps wait a quarter of their time for instructions, docs/gpu-tuning-log.md).
      // The first phase takes each particle's first bubble step and its predictor (but for
      // a run's first step, whose bubbles take a phase of their own and whose rates are swept
      // first at the state after them); the second takes each particle's sweep at the
      // midpoint, its corrector and its second bubble step, on the same thread. The corrector
      // writes x, v and rho, which no sweep reads (they read the midpoint's arrays), so it
      // need not wait for the other particles' sweeps. Whether the sweep's order held is known
      // only after the phase's barrier: where it broke, the second bubble step is undone
      // (its state and counters as they were before it), the order sorted and the phase taken
      // again, which gives the CPU's arithmetic.
      const bool in_predictor = A.s->have_rates != 0;
      if (!in_predictor) {
        if (layer_bubbles<Method>(ex, M, A, t, first_dt)) break;
        layer_first_rates(ex, M, A);
      }
      const LayerArrays mid = midpoint_view(A);
      // The sweep holds the frame by reference: the first phase's extremes of x set it.
      detail::CellFrame frame{};
      const LayerSweep<true, true, true, Exec, Kernel, Medium> sweep{ex, M, mid, frame};
      // Lowered in the second phase, read after its barrier.
      ex.lead([&] {
        A.s->order_kept = 1;
        A.s->corrected_ok = 1;
      });
      bool stopped = false;
#if defined(__CUDA_ARCH__)
#pragma unroll 1
#endif
      for (int half = 0; half < 2; ++half) {
        const bool bubbles = half == 0 ? in_predictor : M.strang;
        const double tb = half == 0 ? t : t + 0.5 * dt, dtb = half == 0 ? first_dt : 0.5 * dt;
        const MaxPair none = half == 0 ? no_positions() : MaxPair{0.0, 0.0};
        if (half == 1) {
          ex.lead([&] { sweep.count_near(); });
          if (bubbles) ex.keep_counts();
        }
        const MaxPair r = ex.max_pair(order.n, none, [&](long slot) {
          const long i = order.particle(slot);
          if (i < 0) return none;
          // The particle's own state that the phase reads after its first stores, loaded
          // together at the phase's start: the compiler may not move a load past a store to
          // another array (they might alias), so each of the corrector, the bubble step and
          // the closure would otherwise wait for memory again behind the stores before it.
          BubbleStart b = layer_bubble_start(A, i);
          const ClosureStart own = layer_closure_start(A, i);
          // Of the sweep's sums, only mu is held across the bubble step: its signal speed is
          // the particle's own, own.c, which no part of the phase changes.
          double mu = 0.0;
          if (half == 1) {
            const CorrectorStart start = layer_corrector_start(A, i);
            const auto sums = sweep.sums(i);
            mu = sums.mu;
            bool admissible = true;
            b.rho = layer_correct(A, i, start, sums.acc, sums.drho, dt, admissible);
            if (!admissible) ex.lower(&A.s->corrected_ok, 0);
            if (bubbles) {
              A.R_half[i] = b.R;
              A.Rdot_half[i] = b.Rdot;
              A.h_half[i] = b.h;
            }
          }
          double K = own.K;
          const double R = bubbles ? layer_bubble_from<Method>(ex, M, A, i, b, K, tb, dtb) : b.R;
          return layer_close_in_phase(ex, M, A, i, half, 0.5 * dt, mu, b, R, K, own);
        });
        if (half == 0) {
          if (!layer_predicted(ex, M, A)) {
            stopped = true;
            break;
          }
          frame = cell_frame(M, mid, r);
          continue;
        }
        ex.lead([&] { sweep.finish(r); });
        if (!A.s->order_kept) {  // the same in every thread, after the barrier
          // The second bubble step undone, in a phase: after its barrier every thread has
          // read the flags that the lead then raises again, and the sort's barriers come
          // before the phase that lowers them.
          ex.for_each(order.n, [&](long slot) {
            const long i = order.particle(slot);
            if (i < 0 || !bubbles) return;
            A.R[i] = A.R_half[i];
            A.Rdot[i] = A.Rdot_half[i];
            A.h_bubble[i] = A.h_half[i];
          });
          if (bubbles) ex.restore_counts();
          ex.lead([&] {
            A.s->order_kept = 1;
            A.s->corrected_ok = 1;
            A.s->bubble_failed = static_cast<int>(M.n);
          });
          layer_sort_cells(ex, A, M.n);
          --half;  // the second phase again, in the sorted order
        }
      }
      if (stopped) break;
      ex.lead([&] { layer_add_impulses(*A.s, dt); });  // the thread that summed the forces
      invalid = A.s->corrected_ok == 0;
      if (M.strang && layer_bubble_failure(ex, M, A)) break;
    }
    const double t_new = next.lands ? target : t + dt;
    ex.lead([&] {  // read at the loop's head, after the barriers of the step's end
      A.s->t = t_new;
      A.s->last_dt = dt;
      A.s->steps = steps + 1;
    });
    ring_rate = layer_finish_gas(ex, M, A, order, t_new, steps + 1, !M.verlet);
    layer_check(ex, M, A, invalid);
    if (next.lands) break;
  }
  ex.flush(A.s->stats);
}

/// The fields at the end state for output, as the operators' synchronise() leaves them: the
/// gas phase's closure, then, if steps were taken since the last time (`stale`), the
/// hydrodynamics' pressure update, the closure again. (The foam's pressure is an iteration
/// started from the last one, so the count shows in the last bits.)
template <class Exec, class Kernel, class Medium>
BUBBLY_HD void layer_synchronise(Exec& ex, const LayerModel<Kernel, Medium>& M,
                                 const LayerArrays& A, bool stale) {
  ex.for_each(M.n, [&](long i) { layer_closure(ex, M, A, i); });
  if (stale) ex.for_each(M.n, [&](long i) { layer_closure(ex, M, A, i); });
}

}  // namespace bubbly::gpu
