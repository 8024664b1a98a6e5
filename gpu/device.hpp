#pragma once
// What the rest of the code may ask about the GPU without including CUDA headers.
#include <string>

namespace bubbly::gpu {

/// Number of usable CUDA devices (0 where there is no driver or no device).
int device_count();
/// "NVIDIA H100 80GB HBM3, compute capability 9.0", or why there is none.
std::string describe_device(int device = 0);

}  // namespace bubbly::gpu
