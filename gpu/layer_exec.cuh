#pragma once
// The device executors of gpu/layer_phases.hpp. Device code, for .cu files.
//   BlockExec  one thread block runs one layer, the phases separated by __syncthreads(), the
//              reductions in shared memory (a scene of ~1e3 particles; an ensemble);
//   ClusterExec a thread-block cluster (sm_90: up to 16 blocks, each on its own SM) runs one
//              layer, the phases separated by the cluster's hardware barrier, the reductions
//              through distributed shared memory (a single scene of ~1e3 particles: its
//              arithmetic spread over up to 16 SMs rather than 1);
//   GridExec   a cooperative grid runs one layer, the phases separated by grid-wide syncs, the
//              reductions through the block's shared memory and one atomic per block into
//              rotating global slots (large N).
#include <cooperative_groups.h>

#include "gpu/layer_phases.hpp"

namespace bubbly::gpu {

/// Doubles of shared memory a block reduction needs: two halves of 2 x 32.
inline constexpr int block_reduction_doubles = 128;

/// This thread's items i = first, first + stride, ... < n (stride a multiple of 32, first's
/// lane its thread's), with its warp's trip count: every lane goes round as long as any lane of
/// the warp has an item, and a lane past the end skips the body. A loop that lanes leave on
/// their own counts splits a warp whose last lanes have no particle (the seed's warp 31: 8
/// particles, 24 idle lanes) into two groups that the compiler does not bring together again
/// before the reduction that follows; its shuffles and its barrier then take the path for a
/// divergent warp, one group at a time: 4,500 cycles a phase more than any other warp's, on
/// the step's critical path in the sweep (docs/gpu-tuning-log.md). The items and their order in
/// each thread are the same.
template <class F>
__device__ void warp_strided(long first, long stride, long n, F&& f) {
  const long lane = threadIdx.x & 31u;
  for (long base = first - lane; base < n; base += stride)
    if (base + lane < n) f(base + lane);
}
/// max_over and max_pair_over (gpu/layer_phases.hpp) by warp_strided.
template <class F>
__device__ double warp_strided_max(long first, long stride, long n, double init, F&& f) {
  double m = init;
  warp_strided(first, stride, n, [&](long i) {
    const double x = f(i);
    if (m < x) m = x;
  });
  return m;
}
template <class F>
__device__ MaxPair warp_strided_max_pair(long first, long stride, long n, MaxPair init, F&& f) {
  MaxPair m = init;
  warp_strided(first, stride, n, [&](long i) { raise_pair(m, f(i)); });
  return m;
}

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

/// What the device executors share: the bubble counters, kept per thread and added into
/// the totals by one atomic each (then the executor's barrier), the atomics, and the phase
/// timing (LayerScalars::time_phases: tick() after each barrier, by every thread, so that
/// all count the same barriers; the lead thread adds the cycles).
struct DeviceCounters {
  unsigned long long counts[layer_stat_count] = {};
  LayerScalars* timed = nullptr;  ///< null: not timed
  bool timing_lead = false;
  int phase = 0;
  long long phase_start = 0;
  long long departed = 0;  ///< this thread's clock as it left the last barrier, timed

  __device__ void time_phases(LayerScalars* s, bool lead) {
    if (!s->time_phases) return;
    timed = s;
    timing_lead = lead;
    phase_start = departed = clock64();
  }
  __device__ int phase_slot() const {
    return phase < layer_phase_slots ? phase : layer_phase_slots - 1;
  }
  /// Before a barrier (the cluster's), timed: the warp's work since it left the last one.
  __device__ void arrive() {
    if (timed) offer_work();
  }
  /// The warp's work added to its sum for the phase (LayerScalars::warp_work), by an atomic
  /// whose answer is not waited for. Out of line: the kernel's barriers all call it, and
  /// untimed runs should not carry its code on their path.
  __device__ __noinline__ void offer_work() {
    if ((threadIdx.x & 31u) != 0) return;
    const auto work = static_cast<unsigned long long>(clock64() - departed);
    const unsigned warp = (blockIdx.x * blockDim.x + threadIdx.x) / 32;
    atomicAdd(&timed->warp_work[phase_slot()][warp % layer_max_timed_warps], work);
  }
  /// After a barrier, timed: the lead adds the phase's cycles (again an atomic nobody waits
  /// for); every thread notes when it left.
  __device__ __noinline__ void tick_timed() {
    if (timing_lead) {
      const long long now = clock64();
      atomicAdd(&timed->phase_cycles[phase_slot()],
                static_cast<unsigned long long>(now - phase_start));
      phase_start = now;
    }
    departed = clock64();
    ++phase;
  }
  __device__ void begin_step() { phase = 0; }
  __device__ void tick() {
    if (timed) tick_timed();
  }

  __device__ void count(int slot, long long v) {
    counts[slot] += static_cast<unsigned long long>(v);
  }
  /// The counters kept in local memory (volatile: not in registers held across the bubble
  /// step between keep and restore), and set back to them (a phase taken again).
  volatile unsigned long long kept[layer_stat_count];
  __device__ void keep_counts() {
    for (int k = 0; k < layer_stat_count; ++k) kept[k] = counts[k];
  }
  __device__ void restore_counts() {
    for (int k = 0; k < layer_stat_count; ++k) counts[k] = kept[k];
  }
  __device__ void add_counts(unsigned long long* totals) {
    for (int k = 0; k < layer_stat_count; ++k)
      if (counts[k]) atomicAdd(totals + k, counts[k]), counts[k] = 0;
  }
  __device__ void closure_evaluations(int) {}  // HostExec's diagnostic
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
    warp_strided(threadIdx.x, blockDim.x, n, f);
    __syncthreads();
    tick();
  }
  template <class F>
  __device__ bool any(long n, F&& f) {
    int r = 0;
    warp_strided(threadIdx.x, blockDim.x, n, [&](long i) { r |= f(i) ? 1 : 0; });
    const bool result = __syncthreads_or(r) != 0;
    tick();
    return result;
  }
  template <class F>
  __device__ double max(long n, double init, F&& f) {
    const double m =
        block_max(shared, parity, warp_strided_max(threadIdx.x, blockDim.x, n, init, f));
    tick();
    return m;
  }
  template <class F>
  __device__ MaxPair max_pair(long n, MaxPair init, F&& f) {
    const MaxPair m =
        block_max_pair(shared, parity, warp_strided_max_pair(threadIdx.x, blockDim.x, n, init, f));
    tick();
    return m;
  }
  template <class F>
  __device__ void serial(F&& f) {
    if (threadIdx.x == 0) f();
    __syncthreads();
    tick();
  }
  template <class F>
  __device__ void lead(F&& f) {
    if (threadIdx.x == 0) f();
  }
  template <class F>
  __device__ void pass(long n, F&& f) {
    warp_strided(threadIdx.x, blockDim.x, n, f);
  }
  __device__ static long first_item() { return threadIdx.x; }
  __device__ void flush(unsigned long long* totals) {
    add_counts(totals);
    __syncthreads();
  }
};

/// What the cluster and the grid executors share: the items strided over every thread of the
/// launch, and the one-thread work on Derived::is_lead(); each operation but lead ends in
/// Derived's sync().
template <class Derived>
struct MultiBlockExec : DeviceCounters {
  __device__ static long first() {
    return blockIdx.x * static_cast<long>(blockDim.x) + threadIdx.x;
  }
  __device__ static long stride() { return static_cast<long>(gridDim.x) * blockDim.x; }

  template <class F>
  __device__ void for_each(long n, F&& f) {
    warp_strided(first(), stride(), n, f);
    self().sync();
  }
  template <class F>
  __device__ void serial(F&& f) {
    if (Derived::is_lead()) f();
    self().sync();
  }
  template <class F>
  __device__ void lead(F&& f) {
    if (Derived::is_lead()) f();
  }
  template <class F>
  __device__ void pass(long n, F&& f) {
    warp_strided(first(), stride(), n, f);
  }
  __device__ static long first_item() { return first(); }
  __device__ void flush(unsigned long long* totals) {
    add_counts(totals);
    self().sync();
  }

 private:
  __device__ Derived& self() { return static_cast<Derived&>(*this); }
};

/// Warps a cluster reduction takes: 16 blocks of 128 threads.
inline constexpr int cluster_max_warps = 64;
/// Doubles of shared memory a cluster reduction needs: two halves of 2 x cluster_max_warps.
inline constexpr int cluster_reduction_doubles = 4 * cluster_max_warps;

/// One cluster is the whole grid (at most cluster_max_warps warps in all); the kernel
/// syncs the cluster before its first phase (no block writes into the shared memory of one
/// not yet running) and after its last (none leaves while another may still write into its).
struct ClusterExec : MultiBlockExec<ClusterExec> {
  double* shared;  ///< cluster_reduction_doubles of shared memory
  int parity = 0;  ///< the half of `shared` of the next reduction, as in block_max

  __device__ explicit ClusterExec(double* s) : shared(s) {}

  /// The cluster's barrier, with release and acquire at cluster scope: what a thread wrote
  /// before it, in global or shared memory, is seen by every thread of the cluster after it.
  __device__ static void barrier() { cooperative_groups::this_cluster().sync(); }
  __device__ void sync() {
    arrive();
    barrier();
    tick();
  }
  /// The last thread of the last block: where the cluster has more threads than particles it
  /// has none of its own, so the one-thread work (the wall list's count, the boundary sums)
  /// does not lengthen the phase of particle 0, which also sweeps the wall's images.
  __device__ static bool is_lead() {
    return blockIdx.x == gridDim.x - 1 && threadIdx.x == blockDim.x - 1;
  }

  /// The largest of each of K values over every thread of the cluster, for one barrier: each
  /// warp's maxima (shuffles) are written into every block's shared memory, lane r writing
  /// block r's copy; after the barrier each warp reduces the local copy (a lane per 32
  /// entries, then shuffles). Exact in any order, as a maximum is. The halves alternate as in
  /// block_max: a half is written again only after the next reduction's barrier, which every
  /// reader of its last contents has passed.
  template <int K>
  __device__ void combine(double (&m)[K]) {
    for (int lane_mask = 16; lane_mask > 0; lane_mask >>= 1)
      for (int k = 0; k < K; ++k) {
        const double o = __shfl_xor_sync(0xffffffffu, m[k], lane_mask);
        if (m[k] < o) m[k] = o;
      }
    parity ^= 1;
    double* half = shared + 2 * cluster_max_warps * parity;
    const unsigned lane = threadIdx.x & 31u, warps_per_block = blockDim.x / 32;
    const unsigned warps = gridDim.x * warps_per_block;
    if (lane < gridDim.x) {
      double* copy = cooperative_groups::this_cluster().map_shared_rank(half, lane);
      for (int k = 0; k < K; ++k)
        copy[k * cluster_max_warps + blockIdx.x * warps_per_block + threadIdx.x / 32] = m[k];
    }
    sync();
    // After the barrier every entry a lane reads is loaded before any is compared (lane w and
    // w + 32: no loop), and the K values go through one shuffle tree together: the phase after
    // the barrier waits for one round trip to shared memory, not K, and for one tree's
    // latency. Each value sees the comparisons of the strided loop, in its order (entry 0
    // first, which decides where there are NaNs).
    static_assert(cluster_max_warps <= 64, "a lane reads two entries");
    double r[K], low[K], high[K];
    for (int k = 0; k < K; ++k) {
      const double* values = half + k * cluster_max_warps;
      r[k] = values[0];
      low[k] = lane < warps ? values[lane] : r[k];
      high[k] = lane + 32 < warps ? values[lane + 32] : r[k];
    }
    for (int k = 0; k < K; ++k) {
      if (r[k] < low[k]) r[k] = low[k];
      if (r[k] < high[k]) r[k] = high[k];
    }
    for (int lane_mask = 16; lane_mask > 0; lane_mask >>= 1)
      for (int k = 0; k < K; ++k) {
        const double o = __shfl_xor_sync(0xffffffffu, r[k], lane_mask);
        if (r[k] < o) r[k] = o;
      }
    for (int k = 0; k < K; ++k) m[k] = r[k];
  }

  template <class F>
  __device__ bool any(long n, F&& f) {
    bool r = false;
    warp_strided(first(), stride(), n, [&](long i) { r = f(i) || r; });
    double m[1] = {r ? 1.0 : 0.0};
    combine(m);
    return m[0] > 0.0;
  }
  template <class F>
  __device__ double max(long n, double init, F&& f) {
    double m[1] = {warp_strided_max(first(), stride(), n, init, f)};
    combine(m);
    return m[0];
  }
  template <class F>
  __device__ MaxPair max_pair(long n, MaxPair init, F&& f) {
    const MaxPair p = warp_strided_max_pair(first(), stride(), n, init, f);
    double m[2] = {p.a, p.b};
    combine(m);
    return {m[0], m[1]};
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
struct GridExec : MultiBlockExec<GridExec> {
  double* shared;  ///< block_reduction_doubles of shared memory
  unsigned long long* slots;
  int turn = 0;    ///< the pair of slots of the next reduction, 0 1 2 0 ... (every thread)
  int parity = 0;  ///< block_max's half of `shared`

  __device__ GridExec(double* s, unsigned long long* grid_slots) : shared(s), slots(grid_slots) {}

  __device__ void sync() {
    cooperative_groups::this_grid().sync();
    tick();
  }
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
  __device__ bool any(long n, F&& f) {
    int r = 0;
    warp_strided(first(), stride(), n, [&](long i) { r |= f(i) ? 1 : 0; });
    return combine(__syncthreads_or(r) ? 1ull : 0ull) != 0;
  }
  template <class F>
  __device__ double max(long n, double init, F&& f) {
    const double m = warp_strided_max(first(), stride(), n, init, f);
    return from_ordered_key(combine(ordered_key(block_max(shared, parity, m))));
  }
  template <class F>
  __device__ MaxPair max_pair(long n, MaxPair init, F&& f) {
    const MaxPair m =
        block_max_pair(shared, parity, warp_strided_max_pair(first(), stride(), n, init, f));
    unsigned long long a = ordered_key(m.a), b = ordered_key(m.b);
    combine(a, b);
    return {from_ordered_key(a), from_ordered_key(b)};
  }
};

}  // namespace bubbly::gpu
