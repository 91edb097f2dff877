// The skeleton's inner loops (internal to simhuman::systems), built like the
// skinning kernels: skeleton_kernels.cpp once for the baseline and, as
// skeleton_kernels_avx2.cpp, once with AVX2 + FMA; skeleton.cpp picks one at run
// time. No C++ library headers, so nothing inline is compiled for AVX2 by accident.
#pragma once
#include <cstddef>
#include <cstdint>

namespace simhuman::systems::kernels {

struct SkeletonKernels {
  /// s[i], c[i] = sin, cos of x[i] (see systems::fast_sincos).
  void (*sincos)(const float* x, float* s, float* c, std::size_t n);
  /// world[i] = world[parents[i]] (or root) · T(c_i)·Rx·Ry·Rz·T(−c_i) for i in
  /// [from, to); 16 column-major floats per matrix, 3 floats per centre and angle
  /// triple, all indexed by joint. With `order` (a permutation of all joints in
  /// which parents come first; from must be 0 and to the joint count) the joints
  /// are visited in that order instead of by index.
  void (*local_to_world)(const std::int16_t* parents, const float* centres, const float* angles, const float* root,
                         float* world, std::size_t from, std::size_t to, const std::uint16_t* order);
};

SkeletonKernels skeleton_baseline_kernels();
#if defined(__x86_64__)
SkeletonKernels skeleton_avx2_kernels();
#endif

}  // namespace simhuman::systems::kernels
