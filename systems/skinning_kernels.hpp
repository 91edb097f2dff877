// The skinning inner loops (internal to simhuman::systems). skinning_kernels.cpp is
// compiled twice on x86-64: once for the baseline and once, as
// skinning_kernels_avx2.cpp, with AVX2 + FMA; skinning.cpp picks one at run time.
// The kernels include no C++ library headers, so no inline function is compiled
// with the wider instruction set by accident.
#pragma once
#include <cstddef>
#include <cstdint>

namespace simhuman::systems::kernels {

struct SkinKernels {
  /// out = M * in for vertices [begin, end) of the six planes (stride floats apart);
  /// m is a column-major 4x4 rigid matrix, normals use its upper 3x3.
  void (*rigid)(const float* m, const float* in, float* out, std::size_t stride, std::uint32_t begin,
                std::uint32_t end);
  /// out = (sum_i w_i M_{j_i}) * in with k influences per vertex; mats holds 16
  /// floats per joint; normals are renormalised when normalize is set.
  void (*blend)(const float* mats, const std::uint16_t* joints, const float* weights, int k, const float* in,
                float* out, std::size_t stride, std::uint32_t begin, std::uint32_t end, bool normalize);
};

SkinKernels baseline_kernels();
#if defined(__x86_64__)
SkinKernels avx2_kernels();
#endif

}  // namespace simhuman::systems::kernels
