#pragma once
// Layers resident on the GPU: the whole coupled step of gpu/layer_phases.hpp run by one thread
// block per layer (one layer: a scene; many: an ensemble of independent scenes in one launch),
// or one layer by a thread-block cluster or a cooperative grid (LayerLayout). Host code, no
// CUDA header.
//
//   gpu::DeviceLayers<CubicSpline<1>> layers({model});   // device 0; throws without one
//   layers.upload(0, host_arrays);                        // every array and the scalars
//   layers.run_to(ode::Method::dopri5, target, t_stop, max_steps, rule);
//   layers.download(0, host_arrays, true, events);        // scalars, events, fields
//
// The particle data stays on the device between calls: a call copies nothing but what it is
// asked to. Each layer has its own arrays (its own particle count); run_to takes every layer's
// steps to the same target (each with its own clock and step sequence).
#include <memory>
#include <string>
#include <vector>

#include "gpu/layer_phases.hpp"
#include "physics/ikw_particle.hpp"
#include "physics/kernels.hpp"
#include "solvers/method.hpp"

namespace bubbly::gpu {

/// Threads per block of the block and grid layouts: a power of two.
inline constexpr int layer_block_size = 512;
/// Blocks of a cluster: 16 is the most an H100 / H200 takes (a non-portable size).
inline constexpr int cluster_max_blocks = 16;
/// Threads per block of a cluster: a warp per SM sub-partition, and the kernel's
/// __launch_bounds__, which lets it keep up to 255 registers a thread (the 512-thread kernels
/// get 128, and spill).
inline constexpr int cluster_block_size = 128;
/// A single layer of more particles than this runs on a cooperative grid (GridExec: as many
/// blocks as fit on the device, grid-wide syncs between phases), by default.
inline constexpr long grid_threshold = cluster_max_blocks * layer_block_size;
/// A single layer of fewer particles than this runs in one block, by default.
inline constexpr long cluster_threshold = 256;

/// How a single layer is laid out on the device (an ensemble's layers take one block each):
///   block    one thread block (one SM), __syncthreads() between phases (BlockExec);
///   cluster  a thread-block cluster of up to 16 blocks of 128 threads on as many SMs (a
///            particle per thread up to 2048 particles, more per thread above), the hardware's
///            cluster barrier between phases, reductions in distributed shared memory
///            (ClusterExec; sm_90), at most grid_threshold particles;
///   grid     a cooperative grid of as many blocks as are resident, grid-wide syncs (GridExec);
///   automatic  block below cluster_threshold particles, cluster up to grid_threshold (block
///            where no cluster fits), grid above.
enum class LayerLayout { automatic, block, cluster, grid };

template <class Kernel>
class DeviceLayers {
 public:
  using Model = LayerModel<Kernel, IkwParticleSystem>;

  /// Allocates every layer's arrays on `device`. fused_multiply_add false: the kernels built
  /// with -fmad=false, which evaluate every expression in the same roundings as the host
  /// (tests). `layout`: of a single layer (several layers take one block each; another
  /// layout for them is a std::invalid_argument, as is a cluster of more than
  /// grid_threshold particles). Throws std::runtime_error ("no CUDA device found", or
  /// CUDA's text).
  explicit DeviceLayers(const std::vector<Model>& models, int device = 0,
                        bool fused_multiply_add = true,
                        LayerLayout layout = LayerLayout::automatic);
  ~DeviceLayers();
  DeviceLayers(const DeviceLayers&) = delete;
  DeviceLayers& operator=(const DeviceLayers&) = delete;

  int count() const;
  const Model& model(int k) const;
  /// Copies every array of layer k (n entries each; no events) and its scalars from `host`.
  void upload(int k, const LayerArrays& host);
  /// Copies layer k's scalars from host.s only (the clock, between calls).
  void upload_scalars(int k, const LayerScalars& s);
  /// Copies layer k's scalars back into *host.s and appends the stage events recorded since
  /// the last download to `events` (clearing them on the device); with `fields` also every
  /// array.
  void download(int k, LayerArrays& host, bool fields, std::vector<StageEvent>& events);
  /// Every layer's steps up to target (layer_run_to). Throws std::invalid_argument for cvode.
  /// launch_run() then finish_run().
  void run_to(ode::Method method, double target, double t_stop, long max_steps,
              const StepRule& rule);
  /// The same steps launched without waiting for them: finish_run() waits, and nothing but
  /// take_fields() may be asked of the device in between.
  void launch_run(ode::Method method, double target, double t_stop, long max_steps,
                  const StepRule& rule);
  void finish_run();
  /// The fields at the end state for output (layer_synchronise), every layer; `stale`: steps
  /// were taken since the last call.
  void synchronise(bool stale = true);
  /// A single layer: synchronise(stale), its scalars and fields copied back behind it, and
  /// then the steps of launch_run(...) launched behind the copy, none waited for: the host
  /// waits for the copy alone in take_fields() and may write the output while the steps run
  /// (finish_run() waits for them).
  void synchronise_then_launch(bool stale, ode::Method method, double target, double t_stop,
                               long max_steps, const StepRule& rule);
  /// After synchronise_then_launch: its scalars into *host.s and its fields into host's
  /// arrays, as download(0, host, true, ...) would bring them (the synchronisation records no
  /// stage change: a std::logic_error if one came).
  void take_fields(LayerArrays& host);
  /// Device time of the last run_to, s (CUDA events).
  double last_run_seconds() const;
  /// The blocks and threads per block of the last run_to (0 before): the layout's launch
  /// (a cluster's shape is found at the first run_to, for its method's kernel, and where none
  /// fits an automatic layout becomes a block).
  unsigned launch_blocks() const;
  unsigned launch_threads() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> d_;
};

/// "auto", "block", "cluster", "grid" (the scene's cuda_layout); std::invalid_argument for
/// another name.
LayerLayout layer_layout_named(const std::string& name);
const char* layer_layout_name(LayerLayout layout);

/// The kernel the device is built for (each kernel type is another set of instantiations;
/// scenes with another are refused with backend = "cuda").
extern template class DeviceLayers<CubicSpline<1>>;

/// Measured device-to-device copy bandwidth (bytes read + bytes written per second) of a
/// cudaMemcpy of `bytes` bytes, the median of `repeats`: the floor a memory-bound step is
/// measured against.
double device_copy_bandwidth(std::size_t bytes, int repeats = 20, int device = 0);

}  // namespace bubbly::gpu
