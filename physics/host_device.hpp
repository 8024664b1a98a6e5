#pragma once
// Marks a function as callable from host and device code. Physics laws and solver steps are
// written once and compiled by both the host compiler and nvcc; nothing else in physics/ may
// depend on CUDA.
#if defined(__CUDACC__)
#define BUBBLY_HD __host__ __device__
#else
#define BUBBLY_HD
#endif

// Marks a phase of a kernel's time loop (gpu/layer_phases.hpp): inlined into every kernel
// that calls it. Left to itself, nvcc's inliner leaves a large phase out of line once a kernel
// passes its budget; out of line, the phase reads the layer through generic pointers and its
// parameters from memory rather than the constant bank, and the seed's step took 1.13 to 1.32
// times as long (docs/gpu-tuning-log.md, "The out-of-line phases"). The host compiler keeps its
// own judgement.
#if defined(__CUDA_ARCH__)
#define BUBBLY_INLINED_IN_KERNEL __forceinline__
#else
#define BUBBLY_INLINED_IN_KERNEL inline
#endif

// Loop pragmas for code both compilers take. BUBBLY_ROLLED_ON_DEVICE: the device compiler
// keeps the loop rolled (one copy of its body in the kernel: fewer instructions to fetch) and
// the host's unrolls it (constant indices fold). BUBBLY_UNROLLED: unrolled by both (its index
// picks registers).
#if defined(__CUDA_ARCH__)
#define BUBBLY_ROLLED_ON_DEVICE _Pragma("unroll 1")
#define BUBBLY_UNROLLED _Pragma("unroll")
#elif defined(__CUDACC__)
// nvcc's host pass: its front end knows no GCC pragma and GCC no CUDA one; its host code
// (the device's emulation) is left to the host compiler.
#define BUBBLY_ROLLED_ON_DEVICE
#define BUBBLY_UNROLLED
#elif defined(__clang__)
#define BUBBLY_ROLLED_ON_DEVICE _Pragma("unroll")
#define BUBBLY_UNROLLED _Pragma("unroll")
#elif defined(__GNUC__)
#define BUBBLY_ROLLED_ON_DEVICE _Pragma("GCC unroll 8")
#define BUBBLY_UNROLLED _Pragma("GCC unroll 8")
#else
#define BUBBLY_ROLLED_ON_DEVICE
#define BUBBLY_UNROLLED
#endif
