// The skeleton kernels built for AVX2 + FMA (x86-64 only; see skeleton_kernels.hpp).
#if defined(__x86_64__)
#define SIMHUMAN_KERNEL_SET avx2
#include "systems/skeleton_kernels.cpp"  // NOLINT(bugprone-suspicious-include): these kernels again, built for AVX2
#endif
