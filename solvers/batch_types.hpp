#pragma once
// What a batch call takes and gives back, apart from the integration itself: the arrays of its
// systems and the result with the failed ones. Host only, but free of OpenMP and SUNDIALS, so
// that the CUDA backend (gpu/ode_batch.hpp) returns the same types as integrate_batch.
#include <string>
#include <vector>

#include "solvers/ode.hpp"

namespace bubbly::ode {

struct BatchArrays {
  double* y = nullptr;       ///< states, y[k * stride + i]
  long stride = 0;           ///< distance between components (0: the batch's count)
  double* h = nullptr;       ///< per-system step sizes, in/out (null: estimated every call)
  Status* status = nullptr;  ///< per-system outcome, out (may be null)
};

struct Failure {
  long index;          ///< system index in the batch
  double t;            ///< time it reached
  Status status;       ///< why it stopped
  std::string detail;  ///< the solver's own message, if it gave one (CVODE)
};

struct BatchResult {
  Stats stats;                    ///< summed over the batch
  std::vector<Failure> failures;  ///< sorted by index
  bool ok() const { return failures.empty(); }
};

}  // namespace bubbly::ode
