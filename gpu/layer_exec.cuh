#pragma once
// The device executors of gpu/layer_phases.hpp. Device code, for .cu files.
//   BlockExec  one thread block runs one layer, the phases separated by __syncthreads(), the
//              reductions in shared memory (a scene of ~1e3 particles; an ensemble);
//   GridExec   a cooperative grid runs one layer, the phases separated by grid-wide syncs, the
//              reductions through the block's shared memory and one atomic per block into
//              rotating global slots (large N).
#include <cooperative_groups.h>

#include <cstddef>

#include "gpu/layer_phases.hpp"

namespace bubbly::gpu {

/// Doubles of shared memory a block reduction needs: two halves of 2 x 32.
inline constexpr int block_reduction_doubles = 128;

/// The half of `shared` for the next block reduction. The halves alternate (`parity` flips
/// per call, the same in every thread): a thread writes a half again only after the next
/// call's barrier, which every reader of its last contents has passed.
__device__ inline double* next_half(double* shared, int& parity) {
  parity ^= 1;
  return shared + 64 * parity;
}

/// The largest of one value per thread over the block (blockDim.x a multiple of 32, at most
/// 1024), returned to every thread, for one barrier: across each warp by shuffles, then every
/// thread over the warps' results. Exact in any order, as a maximum is.
__device__ inline double block_max(double* shared, int& parity, double m) {
  for (int lane_mask = 16; lane_mask > 0; lane_mask >>= 1) {
    const double o = __shfl_xor_sync(0xffffffffu, m, lane_mask);
    if (m < o) m = o;
  }
  double* half = next_half(shared, parity);
  if ((threadIdx.x & 31u) == 0) half[threadIdx.x / 32] = m;
  __syncthreads();
  double r = half[0];
  for (unsigned w = 1; w < blockDim.x / 32; ++w) {
    const double o = half[w];
    if (r < o) r = o;
  }
  return r;
}

/// The same for two maxima at once.
__device__ inline MaxPair block_max_pair(double* shared, int& parity, MaxPair m) {
  for (int lane_mask = 16; lane_mask > 0; lane_mask >>= 1)
    raise_pair(m, {__shfl_xor_sync(0xffffffffu, m.a, lane_mask),
                   __shfl_xor_sync(0xffffffffu, m.b, lane_mask)});
  double* half = next_half(shared, parity);
  if ((threadIdx.x & 31u) == 0) {
    half[threadIdx.x / 32] = m.a;
    half[32 + threadIdx.x / 32] = m.b;
  }
  __syncthreads();
  MaxPair r{half[0], half[32]};
  for (unsigned w = 1; w < blockDim.x / 32; ++w) raise_pair(r, {half[w], half[32 + w]});
  return r;
}

/// Bytes of shared memory that hold a layer of n particles whole: its scalars and every array.
__host__ __device__ constexpr std::size_t staged_layer_bytes(long n) {
  return (sizeof(LayerScalars) + 7) / 8 * 8 +
         static_cast<std::size_t>(n) *
             (layer_double_arrays * sizeof(double) + layer_int_arrays * sizeof(int));
}

/// Points the layer's scalars and then as many of its arrays as fit into `bytes` of `pool` (a
/// block's shared memory), the most used first; the others stay in global memory. A block
/// runs its layer alone (BlockExec), so the phases work on shared memory as they would on
/// global: the same reads, writes, barriers and atomics, at a fraction of the latency (the
/// seed's step is bound by it: a phase is a few dependent loads per particle).
__device__ inline void stage_layer(LayerArrays& A, long n, unsigned char* pool, std::size_t bytes) {
  std::size_t used = 0;
  const auto take = [&](std::size_t size) -> unsigned char* {
    if (used + size > bytes) return nullptr;
    unsigned char* p = pool + used;
    used += (size + 7) / 8 * 8;
    return p;
  };
  if (unsigned char* p = take(sizeof(LayerScalars))) A.s = reinterpret_cast<LayerScalars*>(p);
  // The pair sweep's and the bubbles' arrays first, the stage bookkeeping's last.
  double* LayerArrays::*const doubles[] = {
      &LayerArrays::x,       &LayerArrays::v,    &LayerArrays::m,        &LayerArrays::rho,
      &LayerArrays::pr2,     &LayerArrays::c,    &LayerArrays::acc,      &LayerArrays::drho,
      &LayerArrays::R,       &LayerArrays::Rdot, &LayerArrays::h_bubble, &LayerArrays::stage,
      &LayerArrays::K,       &LayerArrays::p,    &LayerArrays::p_gas,    &LayerArrays::inv_rho2,
      &LayerArrays::x0,      &LayerArrays::v0,   &LayerArrays::rho0,     &LayerArrays::Kdot,
      &LayerArrays::K3,      &LayerArrays::t3,   &LayerArrays::rate,     &LayerArrays::near_force,
      &LayerArrays::bubble_t};
  int* LayerArrays::*const ints[] = {&LayerArrays::cell,         &LayerArrays::by_cell,
                                     &LayerArrays::slot,         &LayerArrays::neighbours,
                                     &LayerArrays::by_x,         &LayerArrays::entered,
                                     &LayerArrays::bubble_status};
  static_assert(sizeof(doubles) / sizeof(doubles[0]) == layer_double_arrays);
  static_assert(sizeof(ints) / sizeof(ints[0]) == layer_int_arrays);
  const auto bytes_n = [&](std::size_t each) { return static_cast<std::size_t>(n) * each; };
  for (auto f : doubles)
    if (unsigned char* p = take(bytes_n(sizeof(double)))) A.*f = reinterpret_cast<double*>(p);
  for (auto f : ints)
    if (unsigned char* p = take(bytes_n(sizeof(int)))) A.*f = reinterpret_cast<int*>(p);
}

/// Copies the scalars and every array whose place differs between `from` and `to` (the
/// staged ones, either way), then a barrier.
__device__ inline void copy_staged(const LayerArrays& from, const LayerArrays& to, long n) {
  const auto copy = [&](auto* src, auto* dst, long count) {
    if (src == dst) return;
    for (long i = threadIdx.x; i < count; i += blockDim.x) dst[i] = src[i];
  };
  copy(reinterpret_cast<const unsigned long long*>(from.s),
       reinterpret_cast<unsigned long long*>(to.s),
       static_cast<long>(sizeof(LayerScalars) / sizeof(unsigned long long)));
  copy(from.x, to.x, n), copy(from.v, to.v, n), copy(from.m, to.m, n);
  copy(from.rho, to.rho, n), copy(from.pr2, to.pr2, n), copy(from.c, to.c, n);
  copy(from.acc, to.acc, n), copy(from.drho, to.drho, n), copy(from.R, to.R, n);
  copy(from.Rdot, to.Rdot, n), copy(from.h_bubble, to.h_bubble, n);
  copy(from.stage, to.stage, n), copy(from.K, to.K, n), copy(from.p, to.p, n);
  copy(from.p_gas, to.p_gas, n), copy(from.inv_rho2, to.inv_rho2, n), copy(from.x0, to.x0, n);
  copy(from.v0, to.v0, n), copy(from.rho0, to.rho0, n), copy(from.Kdot, to.Kdot, n);
  copy(from.K3, to.K3, n), copy(from.t3, to.t3, n), copy(from.rate, to.rate, n);
  copy(from.near_force, to.near_force, n), copy(from.bubble_t, to.bubble_t, n);
  copy(from.cell, to.cell, n), copy(from.by_cell, to.by_cell, n), copy(from.slot, to.slot, n);
  copy(from.neighbours, to.neighbours, n), copy(from.by_x, to.by_x, n);
  copy(from.entered, to.entered, n), copy(from.bubble_status, to.bubble_status, n);
  __syncthreads();
}

/// What both device executors share: the bubble counters, kept per thread and added into
/// the totals by one atomic each (then the executor's barrier), and the atomics.
struct DeviceCounters {
  unsigned long long counts[layer_stat_count] = {};

  __device__ void count(int slot, long long v) {
    counts[slot] += static_cast<unsigned long long>(v);
  }
  __device__ void add_counts(unsigned long long* totals) {
    for (int k = 0; k < layer_stat_count; ++k)
      if (counts[k]) atomicAdd(totals + k, counts[k]), counts[k] = 0;
  }
  __device__ unsigned long long increment(unsigned long long* counter) {
    return atomicAdd(counter, 1ull);
  }
  __device__ void lower(int* slot, int v) { atomicMin(slot, v); }
};

/// The block size must be a multiple of 32, at most 1024 (block_max).
struct BlockExec : DeviceCounters {
  double* shared;  ///< block_reduction_doubles of shared memory
  int parity = 0;  ///< block_max's half of `shared`

  __device__ explicit BlockExec(double* s) : shared(s) {}

  template <class F>
  __device__ void for_each(long n, F&& f) {
    for (long i = threadIdx.x; i < n; i += blockDim.x) f(i);
    __syncthreads();
  }
  template <class F>
  __device__ bool any(long n, F&& f) {
    int r = 0;
    for (long i = threadIdx.x; i < n; i += blockDim.x) r |= f(i) ? 1 : 0;
    return __syncthreads_or(r) != 0;
  }
  template <class F>
  __device__ double max(long n, double init, F&& f) {
    return block_max(shared, parity, max_over(threadIdx.x, blockDim.x, n, init, f));
  }
  template <class F>
  __device__ MaxPair max_pair(long n, MaxPair init, F&& f) {
    return block_max_pair(shared, parity, max_pair_over(threadIdx.x, blockDim.x, n, init, f));
  }
  template <class F>
  __device__ void serial(F&& f) {
    if (threadIdx.x == 0) f();
    __syncthreads();
  }
  template <class F>
  __device__ void lead(F&& f) {
    if (threadIdx.x == 0) f();
  }
  __device__ void flush(unsigned long long* totals) {
    add_counts(totals);
    __syncthreads();
  }
};

/// A double as an unsigned key in the same order (non-NaN values): a max over keys by
/// atomicMax is the max over the doubles, exact in any order.
__device__ inline unsigned long long ordered_key(double x) {
  const auto b = static_cast<unsigned long long>(__double_as_longlong(x));
  return (b >> 63) ? ~b : b | (1ull << 63);
}
__device__ inline double from_ordered_key(unsigned long long k) {
  const unsigned long long b = (k >> 63) ? k & ~(1ull << 63) : ~k;
  return __longlong_as_double(static_cast<long long>(b));
}

/// The block size as for BlockExec; `slots` are grid_reduction_slots zeroed words of global
/// memory.
struct GridExec : DeviceCounters {
  double* shared;  ///< block_reduction_doubles of shared memory
  unsigned long long* slots;
  int turn = 0;    ///< the pair of slots of the next reduction, 0 1 2 0 ... (every thread)
  int parity = 0;  ///< block_max's half of `shared`

  __device__ GridExec(double* s, unsigned long long* grid_slots) : shared(s), slots(grid_slots) {}

  __device__ static void sync() { cooperative_groups::this_grid().sync(); }
  __device__ static long first() {
    return blockIdx.x * static_cast<long>(blockDim.x) + threadIdx.x;
  }
  __device__ static long stride() { return static_cast<long>(gridDim.x) * blockDim.x; }
  __device__ static bool is_lead() { return blockIdx.x == 0 && threadIdx.x == 0; }

  /// The two words of the next reduction, of three such pairs in turn; the pair after it is
  /// cleared now (its last readers read it before the previous grid sync).
  __device__ unsigned long long* next_slot() {
    unsigned long long* s = slots + 2 * turn;
    turn = turn == 2 ? 0 : turn + 1;
    if (is_lead()) slots[2 * turn] = slots[2 * turn + 1] = 0;
    return s;
  }
  /// Combines one key per block by atomicMax, then every thread reads the result.
  __device__ unsigned long long combine(unsigned long long key) {
    unsigned long long* slot = next_slot();
    if (threadIdx.x == 0) atomicMax(slot, key);
    sync();
    return *static_cast<volatile unsigned long long*>(slot);
  }
  /// The same for two keys, in one grid sync.
  __device__ void combine(unsigned long long& a, unsigned long long& b) {
    unsigned long long* slot = next_slot();
    if (threadIdx.x == 0) atomicMax(slot, a), atomicMax(slot + 1, b);
    sync();
    a = static_cast<volatile unsigned long long*>(slot)[0];
    b = static_cast<volatile unsigned long long*>(slot)[1];
  }
  template <class F>
  __device__ void for_each(long n, F&& f) {
    for (long i = first(); i < n; i += stride()) f(i);
    sync();
  }
  template <class F>
  __device__ bool any(long n, F&& f) {
    int r = 0;
    for (long i = first(); i < n; i += stride()) r |= f(i) ? 1 : 0;
    return combine(__syncthreads_or(r) ? 1ull : 0ull) != 0;
  }
  template <class F>
  __device__ double max(long n, double init, F&& f) {
    const double m = max_over(first(), stride(), n, init, f);
    return from_ordered_key(combine(ordered_key(block_max(shared, parity, m))));
  }
  template <class F>
  __device__ MaxPair max_pair(long n, MaxPair init, F&& f) {
    const MaxPair m = block_max_pair(shared, parity, max_pair_over(first(), stride(), n, init, f));
    unsigned long long a = ordered_key(m.a), b = ordered_key(m.b);
    combine(a, b);
    return {from_ordered_key(a), from_ordered_key(b)};
  }
  template <class F>
  __device__ void serial(F&& f) {
    if (is_lead()) f();
    sync();
  }
  template <class F>
  __device__ void lead(F&& f) {
    if (is_lead()) f();
  }
  __device__ void flush(unsigned long long* totals) {
    add_counts(totals);
    sync();
  }
};

}  // namespace bubbly::gpu
