#pragma once
// A fixed-size vector for SPH written once for any dimension D (1, 2 or 3).
#include "physics/host_device.hpp"

namespace bubbly {

template <int D>
struct Vec {
  double c[D];

  BUBBLY_HD double& operator[](int k) { return c[k]; }
  BUBBLY_HD double operator[](int k) const { return c[k]; }
};

template <int D>
BUBBLY_HD inline double dot(const Vec<D>& a, const Vec<D>& b) {
  double s = 0.0;
  for (int k = 0; k < D; ++k) s += a[k] * b[k];
  return s;
}

template <int D>
BUBBLY_HD inline Vec<D> operator-(const Vec<D>& a, const Vec<D>& b) {
  Vec<D> r;
  for (int k = 0; k < D; ++k) r[k] = a[k] - b[k];
  return r;
}

template <int D>
BUBBLY_HD inline Vec<D> operator*(double s, const Vec<D>& a) {
  Vec<D> r;
  for (int k = 0; k < D; ++k) r[k] = s * a[k];
  return r;
}

}  // namespace bubbly
