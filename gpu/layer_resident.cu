#include <cuda_runtime.h>

#include <algorithm>
#include <cstring>
#include <stdexcept>
#include <string>
#include <type_traits>
#include <vector>

#include "gpu/cuda_error.cuh"
#include "gpu/device.hpp"
#include "gpu/layer_kernels.hpp"
#include "gpu/layer_resident.hpp"
#include "gpu/ode_batch.hpp"

namespace bubbly::gpu {

namespace {

void check(cudaError_t e, const char* what) { throw_on_cuda_error(e, "the resident layer", what); }

template <class T>
void allocate(T*& p, std::size_t count, const char* what) {
  check(cudaMalloc(&p, count * sizeof(T)), what);
}

/// Calls fn(member) for the member pointer of every per-particle array of a layer (the one
/// list: allocation, copies and freeing all go through it).
template <class Fn>
void for_each_member(Fn&& fn) {
  using L = LayerArrays;
  // clang-format off
  for (auto f : {&L::x, &L::v, &L::m, &L::rho, &L::p, &L::c, &L::R, &L::Rdot, &L::h_bubble,
                 &L::stage, &L::K, &L::p_gas, &L::K3, &L::t3, &L::Kdot, &L::acc, &L::drho,
                 &L::pr2, &L::inv_rho2, &L::x0, &L::v0, &L::rho0, &L::rate, &L::near_force,
                 &L::ambient_acc, &L::ambient_power, &L::bubble_t, &L::K_start, &L::p_start,
                 &L::c_start, &L::p_gas_start, &L::K_end, &L::p_end, &L::c_end,
                 &L::p_gas_end, &L::Kdot_before, &L::x_mid, &L::v_mid,
                 &L::rho_mid, &L::R_half, &L::Rdot_half, &L::h_half})
    fn(f);
  for (auto f : {&L::neighbours, &L::cell, &L::by_cell, &L::slot, &L::by_x, &L::entered,
                 &L::bubble_status, &L::outer, &L::work, &L::x_place, &L::foam_finished})
    fn(f);
  // clang-format on
}

/// Each array's start in a layer's block, a multiple of this (the alignment cudaMalloc gives).
constexpr std::size_t array_alignment = 256;

std::size_t aligned_bytes(std::size_t bytes) {
  return (bytes + array_alignment - 1) / array_alignment * array_alignment;
}

/// Calls fn(member, offset in the block, bytes) for every per-particle array of a layer of n
/// entries (the work order's n + layer_work_padding), in the block's order: the one layout
/// that allocation and copies share.
template <class Fn>
void for_each_block_member(std::size_t n, Fn&& fn) {
  std::size_t offset = 0;
  for_each_member([&](auto f) {
    using T = std::remove_pointer_t<std::remove_reference_t<decltype(LayerArrays{}.*f)>>;
    std::size_t count = n;
    if constexpr (std::is_same_v<T, int>)
      if (f == &LayerArrays::work) count += static_cast<std::size_t>(layer_work_padding);
    const std::size_t bytes = count * sizeof(T);
    fn(f, offset, bytes);
    offset += aligned_bytes(bytes);
  });
}

/// Bytes of a layer's per-particle arrays of n entries, one after another, each aligned.
std::size_t block_bytes(std::size_t n) {
  std::size_t end = 0;
  for_each_block_member(
      n, [&](auto, std::size_t offset, std::size_t bytes) { end = offset + aligned_bytes(bytes); });
  return end;
}

/// Calls fn(host_array, offset in the block, bytes) for every per-particle array of a layer of
/// n entries, in the block's order.
template <class Fn>
void for_each_block_array(const LayerArrays& h, std::size_t n, Fn&& fn) {
  for_each_block_member(
      n, [&](auto f, std::size_t offset, std::size_t bytes) { fn(h.*f, offset, bytes); });
}

/// A layer's block, copied back into `staging`, spread into host's arrays.
void spread_block(const char* staging, LayerArrays& host, std::size_t n) {
  for_each_block_array(host, n, [&](auto* h, std::size_t offset, std::size_t bytes) {
    std::memcpy(h, staging + offset, bytes);
  });
}

}  // namespace

template <class Kernel>
struct DeviceLayers<Kernel>::Impl {
  int device = 0;
  bool fma = true;
  std::vector<Model> models;
  std::vector<LayerArrays> arrays;  // device pointers, per layer
  // Each layer's per-particle arrays in one allocation, so that a layer's fields come back
  // in one copy (through `staging`, pinned host memory the size of the largest block) rather
  // than one a field: at every output time, which a small scene reaches every few ms.
  std::vector<char*> array_blocks;
  char* staging = nullptr;
  Model* d_models = nullptr;
  LayerArrays* d_arrays = nullptr;
  cudaEvent_t start = nullptr, stop = nullptr;
  // synchronise_then_launch's copies: the scalars into pinned memory too, so that neither
  // copy waits for the host, and the event after them that take_fields() waits for.
  LayerScalars* pinned_scalars = nullptr;
  cudaEvent_t fields_copied = nullptr;
  bool run_launched = false, fields_pending = false;
  double last_run = 0.0;
  unsigned long long* slots = nullptr;  // the grid executor's reduction slots
  LayerLayout layout = LayerLayout::block;
  bool chosen = false;               // layout was asked for, not chosen automatically
  detail::ClusterShape shape{};      // found at the first launch (blocks 0 until then)
  unsigned blocks = 0, threads = 0;  // of the last run_to
  bool grid() const { return layout == LayerLayout::grid; }
  bool cluster() const { return layout == LayerLayout::cluster; }
  /// The cluster's shape for the method's kernel; without one an automatic layout becomes
  /// one block.
  void find_shape(ode::Method method);
  /// layer_synchronise launched on every layer, not waited for.
  void launch_synchronise(bool stale);
};

namespace {

/// The layout of `models` for the one asked for (LayerLayout's rules).
template <class Model>
LayerLayout resolve_layout(const std::vector<Model>& models, LayerLayout wanted) {
  if (models.size() != 1) {
    if (wanted != LayerLayout::automatic && wanted != LayerLayout::block)
      throw std::invalid_argument(std::string("the layout \"") + layer_layout_name(wanted) +
                                  "\" is for a single layer; an ensemble runs one block per layer");
    return LayerLayout::block;
  }
  const long n = models[0].n;
  if (wanted == LayerLayout::cluster && n > grid_threshold)
    throw std::invalid_argument(
        "a cluster holds at most " + std::to_string(grid_threshold) +
        " particles (16 blocks of 128 threads, 4 particles a thread); this layer has " +
        std::to_string(n));
  if (wanted != LayerLayout::automatic) return wanted;
  if (n > grid_threshold) return LayerLayout::grid;
  return n < cluster_threshold ? LayerLayout::block : LayerLayout::cluster;
}

}  // namespace

template <class Kernel>
void DeviceLayers<Kernel>::Impl::find_shape(ode::Method method) {
  if (!cluster() || shape.blocks != 0) return;
  const long n = models[0].n;
  const auto fits = [&](unsigned blocks) {
    const detail::ClusterShape candidate{blocks, static_cast<unsigned>(cluster_block_size)};
    bool ok = false;
    check(
        fma ? detail::cluster_shape_fits<detail::FusedMultiplyAdd, Kernel>(method, candidate, ok)
            : detail::cluster_shape_fits<detail::NoFusedMultiplyAdd, Kernel>(method, candidate, ok),
        "asking whether a cluster fits");
    if (ok) shape = candidate;
    return ok;
  };
  // A particle per thread and a warp beyond the particles' for the lead (the cluster's last
  // thread), whose one-thread work would otherwise hold up the warp of the last particles at
  // every barrier, where 16 blocks allow it and the device takes a cluster that large (a
  // cluster of more than 8 is not portable); else a particle per thread in the fewest blocks
  // that do, and fewer blocks where the device takes no cluster that large.
  const long with_lead_warp =
      ((n + 31) / 32 * 32 + 32 + cluster_block_size - 1) / cluster_block_size;
  if (with_lead_warp >= 2 && with_lead_warp <= cluster_max_blocks &&
      fits(static_cast<unsigned>(with_lead_warp)))
    return;
  const long one_per_thread = (n + cluster_block_size - 1) / cluster_block_size;
  for (auto blocks = static_cast<unsigned>(std::clamp<long>(one_per_thread, 2, cluster_max_blocks));
       blocks >= 2; blocks /= 2)
    if (fits(blocks)) return;
  if (chosen)
    throw std::runtime_error("no thread-block cluster for " + std::to_string(n) +
                             " particles fits on this device (cuda_layout = \"cluster\")");
  layout = LayerLayout::block;
}

template <class Kernel>
DeviceLayers<Kernel>::DeviceLayers(const std::vector<Model>& models, int device,
                                   bool fused_multiply_add, LayerLayout layout)
    : d_(std::make_unique<Impl>()) {
  d_->layout = resolve_layout(models, layout);
  d_->chosen = layout != LayerLayout::automatic;
  const int found = device_count();
  if (found == 0) throw std::runtime_error("no CUDA device found");
  if (device < 0 || device >= found)
    throw std::runtime_error("CUDA device " + std::to_string(device) + " does not exist");
  Impl& d = *d_;
  d.device = device;
  d.fma = fused_multiply_add;
  d.models = models;
  check(cudaSetDevice(device), "cudaSetDevice");
  std::size_t staging_bytes = 0;
  for (const Model& m : models) {
    const auto n = static_cast<std::size_t>(m.n);
    LayerArrays a{};
    // Every per-particle array, n entries, in one block; then the events and the scalars.
    char* block = nullptr;
    const std::size_t bytes = block_bytes(n);
    allocate(block, bytes, "cudaMalloc of the particle arrays");
    d.array_blocks.push_back(block);
    staging_bytes = std::max(staging_bytes, bytes);
    for_each_block_member(n, [&](auto f, std::size_t offset, std::size_t) {
      auto*& p = a.*f;
      p = reinterpret_cast<std::remove_reference_t<decltype(p)>>(block + offset);
    });
    a.event_capacity = std::max<long>(4096, 4 * m.n);
    allocate(a.events, static_cast<std::size_t>(a.event_capacity), "cudaMalloc of the events");
    allocate(a.s, 1, "cudaMalloc of the scalars");
    d.arrays.push_back(a);
  }
  check(cudaMallocHost(&d.staging, staging_bytes), "cudaMallocHost of the staging buffer");
  check(cudaMallocHost(&d.pinned_scalars, sizeof(LayerScalars)),
        "cudaMallocHost of the scalars' staging");
  allocate(d.d_models, models.size(), "cudaMalloc of the models");
  allocate(d.d_arrays, models.size(), "cudaMalloc of the array tables");
  check(
      cudaMemcpy(d.d_models, models.data(), models.size() * sizeof(Model), cudaMemcpyHostToDevice),
      "copying the models");
  check(cudaMemcpy(d.d_arrays, d.arrays.data(), d.arrays.size() * sizeof(LayerArrays),
                   cudaMemcpyHostToDevice),
        "copying the array tables");
  check(cudaEventCreate(&d.start), "cudaEventCreate");
  check(cudaEventCreate(&d.stop), "cudaEventCreate");
  check(cudaEventCreateWithFlags(&d.fields_copied, cudaEventDisableTiming), "cudaEventCreate");
  allocate(d.slots, grid_reduction_slots, "cudaMalloc of the reduction slots");
}

template <class Kernel>
DeviceLayers<Kernel>::~DeviceLayers() {
  // No throwing from here: a failed free leaves nothing for the caller to do.
  Impl& d = *d_;
  cudaSetDevice(d.device);
  // Steps launched and never waited for (the output they ran behind threw) end first.
  cudaDeviceSynchronize();
  for (char* block : d.array_blocks) cudaFree(block);
  for (LayerArrays& a : d.arrays) {
    cudaFree(a.events);
    cudaFree(a.s);
  }
  if (d.staging) cudaFreeHost(d.staging);
  if (d.pinned_scalars) cudaFreeHost(d.pinned_scalars);
  if (d.fields_copied) cudaEventDestroy(d.fields_copied);
  cudaFree(d.d_models);
  cudaFree(d.d_arrays);
  cudaFree(d.slots);
  if (d.start) cudaEventDestroy(d.start);
  if (d.stop) cudaEventDestroy(d.stop);
}

template <class Kernel>
int DeviceLayers<Kernel>::count() const {
  return static_cast<int>(d_->models.size());
}

template <class Kernel>
const typename DeviceLayers<Kernel>::Model& DeviceLayers<Kernel>::model(int k) const {
  return d_->models.at(static_cast<std::size_t>(k));
}

template <class Kernel>
void DeviceLayers<Kernel>::upload(int k, const LayerArrays& host) {
  Impl& d = *d_;
  const auto n = static_cast<std::size_t>(model(k).n);
  check(cudaSetDevice(d.device), "cudaSetDevice");
  for_each_block_array(host, n, [&](const auto* h, std::size_t offset, std::size_t bytes) {
    std::memcpy(d.staging + offset, h, bytes);
  });
  check(cudaMemcpy(d.array_blocks.at(static_cast<std::size_t>(k)), d.staging, block_bytes(n),
                   cudaMemcpyHostToDevice),
        "copying the fields in");
  upload_scalars(k, *host.s);
}

template <class Kernel>
void DeviceLayers<Kernel>::upload_scalars(int k, const LayerScalars& s) {
  const LayerArrays& a = d_->arrays.at(static_cast<std::size_t>(k));
  check(cudaMemcpy(a.s, &s, sizeof s, cudaMemcpyHostToDevice), "copying the scalars in");
}

template <class Kernel>
void DeviceLayers<Kernel>::download(int k, LayerArrays& host, bool fields,
                                    std::vector<StageEvent>& events) {
  const LayerArrays& a = d_->arrays.at(static_cast<std::size_t>(k));
  const auto n = static_cast<std::size_t>(model(k).n);
  check(cudaSetDevice(d_->device), "cudaSetDevice");
  check(cudaMemcpy(host.s, a.s, sizeof(LayerScalars), cudaMemcpyDeviceToHost),
        "copying the scalars back");
  const auto recorded = static_cast<std::size_t>(std::min<unsigned long long>(
      host.s->event_count, static_cast<unsigned long long>(a.event_capacity)));
  if (recorded > 0) {
    const std::size_t first = events.size();
    events.resize(first + recorded);
    check(cudaMemcpy(events.data() + first, a.events, recorded * sizeof(StageEvent),
                     cudaMemcpyDeviceToHost),
          "copying the stage events back");
    const unsigned long long none = 0;
    check(cudaMemcpy(&a.s->event_count, &none, sizeof none, cudaMemcpyHostToDevice),
          "clearing the stage events");
  }
  host.s->event_count = 0;  // so that a later upload_scalars keeps them cleared
  if (!fields) return;
  check(cudaMemcpy(d_->staging, d_->array_blocks.at(static_cast<std::size_t>(k)), block_bytes(n),
                   cudaMemcpyDeviceToHost),
        "copying the fields back");
  spread_block(d_->staging, host, n);
}

template <class Kernel>
void DeviceLayers<Kernel>::run_to(ode::Method method, double target, double t_stop, long max_steps,
                                  const StepRule& rule) {
  launch_run(method, target, t_stop, max_steps, rule);
  finish_run();
}

template <class Kernel>
void DeviceLayers<Kernel>::launch_run(ode::Method method, double target, double t_stop,
                                      long max_steps, const StepRule& rule) {
  require_device_method(method);
  Impl& d = *d_;
  if (d.run_launched) throw std::logic_error("launch_run: the last launch was not waited for");
  check(cudaSetDevice(d.device), "cudaSetDevice");
  check(cudaEventRecord(d.start), "cudaEventRecord");
  const int layers = count();
  d.find_shape(method);
  if (d.grid()) {
    check(cudaMemset(d.slots, 0, grid_reduction_slots * sizeof(unsigned long long)),
          "clearing the slots");
    const long n = d.models[0].n;
    check(d.fma ? detail::launch_run_grid<detail::FusedMultiplyAdd, Kernel>(
                      method, d.models[0], d.arrays[0], n, d.slots, target, t_stop, max_steps, rule,
                      d.blocks)
                : detail::launch_run_grid<detail::NoFusedMultiplyAdd, Kernel>(
                      method, d.models[0], d.arrays[0], n, d.slots, target, t_stop, max_steps, rule,
                      d.blocks),
          "launching the layer kernel (cooperative grid)");
    d.threads = layer_block_size;
  } else if (d.cluster()) {
    check(d.fma ? detail::launch_run_cluster<detail::FusedMultiplyAdd, Kernel>(
                      method, d.models[0], d.arrays[0], d.shape, target, t_stop, max_steps, rule)
                : detail::launch_run_cluster<detail::NoFusedMultiplyAdd, Kernel>(
                      method, d.models[0], d.arrays[0], d.shape, target, t_stop, max_steps, rule),
          "launching the layer kernel (cluster)");
    d.blocks = d.shape.blocks;
    d.threads = d.shape.threads;
  } else {
    if (d.fma)
      detail::launch_run<detail::FusedMultiplyAdd, Kernel>(method, d.d_models, d.d_arrays, layers,
                                                           target, t_stop, max_steps, rule);
    else
      detail::launch_run<detail::NoFusedMultiplyAdd, Kernel>(method, d.d_models, d.d_arrays, layers,
                                                             target, t_stop, max_steps, rule);
    d.blocks = static_cast<unsigned>(layers);
    d.threads = layer_block_size;
  }
  check(cudaGetLastError(), "launching the layer kernel");
  check(cudaEventRecord(d.stop), "cudaEventRecord");
  d.run_launched = true;
}

template <class Kernel>
void DeviceLayers<Kernel>::finish_run() {
  Impl& d = *d_;
  if (!d.run_launched) throw std::logic_error("finish_run: no steps were launched");
  d.run_launched = false;
  check(cudaSetDevice(d.device), "cudaSetDevice");
  check(cudaEventSynchronize(d.stop), "running the layer kernel");
  float ms = 0.0f;
  check(cudaEventElapsedTime(&ms, d.start, d.stop), "cudaEventElapsedTime");
  d.last_run = 1e-3 * ms;
}

template <class Kernel>
void DeviceLayers<Kernel>::Impl::launch_synchronise(bool stale) {
  find_shape(ode::Method::dopri5);  // (a shape found for the run's method stays)
  if (grid()) {
    check(cudaMemset(slots, 0, grid_reduction_slots * sizeof(unsigned long long)),
          "clearing the slots");
    const long n = models[0].n;
    check(fma ? detail::launch_synchronise_grid<detail::FusedMultiplyAdd, Kernel>(
                    models[0], arrays[0], n, slots, stale)
              : detail::launch_synchronise_grid<detail::NoFusedMultiplyAdd, Kernel>(
                    models[0], arrays[0], n, slots, stale),
          "launching the synchronise kernel (cooperative grid)");
  } else if (cluster()) {
    check(fma ? detail::launch_synchronise_cluster<detail::FusedMultiplyAdd, Kernel>(
                    models[0], arrays[0], shape, stale)
              : detail::launch_synchronise_cluster<detail::NoFusedMultiplyAdd, Kernel>(
                    models[0], arrays[0], shape, stale),
          "launching the synchronise kernel (cluster)");
  } else if (fma) {
    detail::launch_synchronise<detail::FusedMultiplyAdd, Kernel>(
        d_models, d_arrays, static_cast<int>(models.size()), stale);
  } else {
    detail::launch_synchronise<detail::NoFusedMultiplyAdd, Kernel>(
        d_models, d_arrays, static_cast<int>(models.size()), stale);
  }
  check(cudaGetLastError(), "launching the synchronise kernel");
}

template <class Kernel>
void DeviceLayers<Kernel>::synchronise(bool stale) {
  Impl& d = *d_;
  check(cudaSetDevice(d.device), "cudaSetDevice");
  d.launch_synchronise(stale);
  check(cudaDeviceSynchronize(), "synchronising the fields");
}

template <class Kernel>
void DeviceLayers<Kernel>::synchronise_then_launch(bool stale, ode::Method method, double target,
                                                   double t_stop, long max_steps,
                                                   const StepRule& rule) {
  Impl& d = *d_;
  if (count() != 1) throw std::logic_error("synchronise_then_launch: a single layer only");
  if (d.fields_pending) throw std::logic_error("synchronise_then_launch: fields not taken");
  check(cudaSetDevice(d.device), "cudaSetDevice");
  d.launch_synchronise(stale);
  // The default stream orders the copies after the synchronisation and the steps after them.
  check(cudaMemcpyAsync(d.pinned_scalars, d.arrays[0].s, sizeof(LayerScalars),
                        cudaMemcpyDeviceToHost),
        "copying the scalars back");
  check(
      cudaMemcpyAsync(d.staging, d.array_blocks[0],
                      block_bytes(static_cast<std::size_t>(d.models[0].n)), cudaMemcpyDeviceToHost),
      "copying the fields back");
  check(cudaEventRecord(d.fields_copied), "cudaEventRecord");
  d.fields_pending = true;
  launch_run(method, target, t_stop, max_steps, rule);
}

template <class Kernel>
void DeviceLayers<Kernel>::take_fields(LayerArrays& host) {
  Impl& d = *d_;
  if (!d.fields_pending) throw std::logic_error("take_fields: no fields were copied");
  d.fields_pending = false;
  check(cudaSetDevice(d.device), "cudaSetDevice");
  check(cudaEventSynchronize(d.fields_copied), "copying the fields back");
  *host.s = *d.pinned_scalars;
  if (host.s->event_count != 0)
    throw std::logic_error("take_fields: stage changes recorded outside the steps");
  spread_block(d.staging, host, static_cast<std::size_t>(d.models[0].n));
}

template <class Kernel>
double DeviceLayers<Kernel>::last_run_seconds() const {
  return d_->last_run;
}

template <class Kernel>
unsigned DeviceLayers<Kernel>::launch_blocks() const {
  return d_->blocks;
}

template <class Kernel>
unsigned DeviceLayers<Kernel>::launch_threads() const {
  return d_->threads;
}

template class DeviceLayers<CubicSpline<1>>;

LayerLayout layer_layout_named(const std::string& name) {
  for (LayerLayout l :
       {LayerLayout::automatic, LayerLayout::block, LayerLayout::cluster, LayerLayout::grid})
    if (name == layer_layout_name(l)) return l;
  throw std::invalid_argument("no layer layout \"" + name + "\" (auto, block, cluster, grid)");
}

const char* layer_layout_name(LayerLayout layout) {
  switch (layout) {
    case LayerLayout::automatic:
      return "auto";
    case LayerLayout::block:
      return "block";
    case LayerLayout::cluster:
      return "cluster";
    case LayerLayout::grid:
      return "grid";
  }
  return "auto";
}

double device_copy_bandwidth(std::size_t bytes, int repeats, int device) {
  check(cudaSetDevice(device), "cudaSetDevice");
  void *a = nullptr, *b = nullptr;
  check(cudaMalloc(&a, bytes), "cudaMalloc for the bandwidth");
  check(cudaMalloc(&b, bytes), "cudaMalloc for the bandwidth");
  check(cudaMemset(a, 1, bytes), "cudaMemset");
  cudaEvent_t e0, e1;
  check(cudaEventCreate(&e0), "cudaEventCreate");
  check(cudaEventCreate(&e1), "cudaEventCreate");
  check(cudaMemcpy(b, a, bytes, cudaMemcpyDeviceToDevice), "warm-up copy");
  std::vector<double> rates;
  for (int r = 0; r < repeats; ++r) {
    check(cudaEventRecord(e0), "cudaEventRecord");
    check(cudaMemcpy(b, a, bytes, cudaMemcpyDeviceToDevice), "device-to-device copy");
    check(cudaEventRecord(e1), "cudaEventRecord");
    check(cudaEventSynchronize(e1), "cudaEventSynchronize");
    float ms = 0.0f;
    check(cudaEventElapsedTime(&ms, e0, e1), "cudaEventElapsedTime");
    rates.push_back(2.0 * static_cast<double>(bytes) / (1e-3 * ms));  // read + write
  }
  cudaEventDestroy(e0);
  cudaEventDestroy(e1);
  cudaFree(a);
  cudaFree(b);
  std::sort(rates.begin(), rates.end());
  return rates[rates.size() / 2];
}

}  // namespace bubbly::gpu
