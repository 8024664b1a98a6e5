#pragma once
// LU factorisation with partial pivoting of a fixed-size N x N matrix held in a plain row-major
// array (Golub & Van Loan, Matrix Computations, alg. 3.4.1). Written here rather than taken from
// Eigen because Eigen 3.4's PartialPivLU is not callable from CUDA device code; the tests check
// this one against Eigen's on the host.
#include <cmath>

#include "physics/host_device.hpp"

namespace bubbly::ode {

/// Factorises a in place (L below the diagonal with unit diagonal, U on and above) and records
/// the row interchanges in piv. Returns false when a pivot is zero or not finite.
template <int N>
BUBBLY_HD bool lu_factor(double* a, int* piv) {
  for (int j = 0; j < N; ++j) {
    int p = j;
    double big = std::fabs(a[j * N + j]);
    for (int i = j + 1; i < N; ++i) {
      const double v = std::fabs(a[i * N + j]);
      if (v > big) {
        big = v;
        p = i;
      }
    }
    piv[j] = p;
    if (!(big > 0.0) || !std::isfinite(big)) return false;
    if (p != j) {
      for (int k = 0; k < N; ++k) {
        const double tmp = a[j * N + k];
        a[j * N + k] = a[p * N + k];
        a[p * N + k] = tmp;
      }
    }
    const double inv = 1.0 / a[j * N + j];
    for (int i = j + 1; i < N; ++i) {
      const double l = a[i * N + j] * inv;
      a[i * N + j] = l;
      for (int k = j + 1; k < N; ++k) a[i * N + k] -= l * a[j * N + k];
    }
  }
  return true;
}

/// Solves A x = b in place (b becomes x) with the factors from lu_factor.
template <int N>
BUBBLY_HD void lu_solve(const double* lu, const int* piv, double* b) {
  for (int j = 0; j < N; ++j) {
    if (piv[j] != j) {
      const double tmp = b[j];
      b[j] = b[piv[j]];
      b[piv[j]] = tmp;
    }
  }
  for (int i = 1; i < N; ++i)
    for (int k = 0; k < i; ++k) b[i] -= lu[i * N + k] * b[k];
  for (int i = N - 1; i >= 0; --i) {
    for (int k = i + 1; k < N; ++k) b[i] -= lu[i * N + k] * b[k];
    b[i] /= lu[i * N + i];
  }
}

}  // namespace bubbly::ode
