#include <cuda_runtime.h>

#include <string>

#include "gpu/device.hpp"

namespace bubbly::gpu {

int device_count() {
  int n = 0;
  if (cudaGetDeviceCount(&n) != cudaSuccess) {
    cudaGetLastError();  // clear the sticky "no device" error
    return 0;
  }
  return n;
}

std::string describe_device(int device) {
  cudaDeviceProp p{};
  if (const cudaError_t e = cudaGetDeviceProperties(&p, device); e != cudaSuccess)
    return std::string("no CUDA device: ") + cudaGetErrorString(e);
  return std::string(p.name) + ", compute capability " + std::to_string(p.major) + "." +
         std::to_string(p.minor);
}

}  // namespace bubbly::gpu
