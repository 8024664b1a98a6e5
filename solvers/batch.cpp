#include "solvers/batch.hpp"

#include <iomanip>

namespace bubbly::ode {

void print_stats(std::ostream& os, const Stats& s) {
  auto row = [&](const char* name, long v) {
    os << std::left << std::setw(29) << name << "= " << v << '\n';
  };
  row("Steps", s.steps);
  row("Rejected steps", s.rejected);
  row("RHS fn evals", s.rhs_evals);
  row("Jac fn evals", s.jac_evals);
  row("LU decompositions", s.lu_decompositions);
  row("NLS iters", s.newton_iterations);
  row("Failed systems", s.failures);
}

void print_failures(std::ostream& os, const std::vector<Failure>& failures) {
  for (const auto& f : failures) {
    os << "system " << f.index << " failed at t = " << std::setprecision(9) << f.t
       << " s: " << status_text(f.status);
    if (!f.detail.empty()) os << " (" << f.detail << ')';
    os << '\n';
  }
}

}  // namespace bubbly::ode
