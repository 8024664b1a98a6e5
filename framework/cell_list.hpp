#pragma once
// Neighbour search through a uniform cell list (counting sort by cell), in any dimension.
// With cells at least the kernel's support wide, a particle's neighbours lie in its own cell
// and the 3^D cells around it: O(N) per build and per sweep, never O(N^2).
#include <algorithm>
#include <array>
#include <cmath>
#include <cstddef>
#include <vector>

namespace bubbly {

template <int D>
class CellList {
 public:
  /// x is component-major (x[k*n + i]); `cell` is the cell width (>= the search radius).
  void build(const double* x, std::size_t n, double cell) {
    n_ = n;
    inv_cell_ = 1.0 / cell;
    for (int k = 0; k < D; ++k) {
      const double* xk = x + k * n;
      double lo = xk[0], hi = xk[0];
      for (std::size_t i = 1; i < n; ++i) {
        lo = std::min(lo, xk[i]);
        hi = std::max(hi, xk[i]);
      }
      origin_[k] = lo;
      dims_[k] = static_cast<long>(std::floor((hi - lo) * inv_cell_)) + 1;
    }
    long total = 1;
    for (int k = 0; k < D; ++k) total *= dims_[k];
    start_.assign(static_cast<std::size_t>(total) + 1, 0);
    cell_of_.resize(n);
    for (std::size_t i = 0; i < n; ++i) {
      cell_of_[i] = flat(coords(x, i));
      ++start_[static_cast<std::size_t>(cell_of_[i]) + 1];
    }
    for (std::size_t c = 1; c < start_.size(); ++c) start_[c] += start_[c - 1];
    order_.resize(n);
    fill_ = start_;
    for (std::size_t i = 0; i < n; ++i)
      order_[static_cast<std::size_t>(fill_[static_cast<std::size_t>(cell_of_[i])]++)] =
          static_cast<long>(i);
  }

  /// Calls fn(j) for every particle j in the cells around particle i (i itself included).
  template <typename Fn>
  void for_each_candidate(const double* x, std::size_t i, Fn&& fn) const {
    const std::array<long, D> c = coords(x, i);
    std::array<long, D> lo, hi;
    for (int k = 0; k < D; ++k) {
      lo[k] = std::max(c[k] - 1, 0L);
      hi[k] = std::min(c[k] + 1, dims_[k] - 1);
    }
    if constexpr (D == 1) {
      // The cells of a 1D row are contiguous in `order_`: one range.
      const long b = start_[static_cast<std::size_t>(lo[0])];
      const long e = start_[static_cast<std::size_t>(hi[0]) + 1];
      for (long s = b; s < e; ++s)
        fn(static_cast<std::size_t>(order_[static_cast<std::size_t>(s)]));
    } else {
      std::array<long, D> q = lo;
      while (true) {
        const long f = flat(q);
        for (long s = start_[static_cast<std::size_t>(f)];
             s < start_[static_cast<std::size_t>(f) + 1]; ++s)
          fn(static_cast<std::size_t>(order_[static_cast<std::size_t>(s)]));
        int k = 0;
        while (k < D && ++q[k] > hi[k]) q[k] = lo[k], ++k;
        if (k == D) break;
      }
    }
  }

  /// Calls fn(j) for every particle in the cells that reach below x0 = bound (a superset of
  /// the particles with x0 < bound): the particles near a wall, without a pass over all.
  template <typename Fn>
  void for_each_below(double bound, Fn&& fn) const {
    const long reach = std::min(static_cast<long>((bound - origin_[0]) * inv_cell_), dims_[0] - 1);
    if (reach < 0) return;
    long outer = 1;
    for (int k = 1; k < D; ++k) outer *= dims_[k];
    for (long o = 0; o < outer; ++o) {
      const long first = o * dims_[0];
      const long b = start_[static_cast<std::size_t>(first)];
      const long e = start_[static_cast<std::size_t>(first + reach) + 1];
      for (long s = b; s < e; ++s)
        fn(static_cast<std::size_t>(order_[static_cast<std::size_t>(s)]));
    }
  }

  /// Particle indices sorted by cell: sweeping in this order keeps neighbours in cache.
  const std::vector<long>& order() const { return order_; }

 private:
  std::array<long, D> coords(const double* x, std::size_t i) const {
    std::array<long, D> c;
    for (int k = 0; k < D; ++k) {
      const long v = static_cast<long>((x[k * n_ + i] - origin_[k]) * inv_cell_);
      c[k] = std::clamp(v, 0L, dims_[k] - 1);
    }
    return c;
  }
  long flat(const std::array<long, D>& c) const {
    long f = 0;
    for (int k = D - 1; k >= 0; --k) f = f * dims_[k] + c[k];
    return f;
  }

  std::size_t n_ = 0;
  double inv_cell_ = 1.0;
  std::array<double, D> origin_{};
  std::array<long, D> dims_{};
  std::vector<long> start_, fill_, cell_of_, order_;
};

}  // namespace bubbly
