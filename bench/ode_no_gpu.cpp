#include "bench/ode.hpp"

namespace bubbly {

int register_gpu_ode_benchmarks() { return 0; }  // a build without the CUDA backend

}  // namespace bubbly
