#pragma once
// Marks a function as callable from host and device code. Physics laws and solver steps are
// written once and compiled by both the host compiler and nvcc; nothing else in physics/ may
// depend on CUDA.
#if defined(__CUDACC__)
#define BUBBLY_HD __host__ __device__
#else
#define BUBBLY_HD
#endif
