// Skinning inner loops; see skinning_kernels.hpp. Compiled once per instruction set.
#include "systems/skinning_kernels.hpp"

#ifndef SIMHUMAN_KERNEL_SET
#define SIMHUMAN_KERNEL_SET baseline
#endif
#define SIMHUMAN_CAT2(a, b) a##b
#define SIMHUMAN_CAT(a, b) SIMHUMAN_CAT2(a, b)

// The 8-wide vector helpers are internal and inlined; without AVX GCC lowers them
// to pairs of SSE operations and warns about an ABI no caller outside this file sees.
#pragma GCC diagnostic ignored "-Wpsabi"

namespace simhuman::systems::kernels {
namespace SIMHUMAN_CAT(set_, SIMHUMAN_KERNEL_SET) {

  typedef float v4 __attribute__((vector_size(16)));

  inline v4 load4(const float* p) {
    v4 r;
    __builtin_memcpy(&r, p, sizeof r);
    return r;
  }

  // o = M * p (+ translation when T) over n vertices of three planes.
  template <bool T>
  inline void rigid3(const float* m, const float* __restrict px, const float* __restrict py, const float* __restrict pz,
                     float* __restrict ox, float* __restrict oy, float* __restrict oz, std::size_t n) {
    const float m00 = m[0], m01 = m[1], m02 = m[2];  // column 0
    const float m10 = m[4], m11 = m[5], m12 = m[6];  // column 1
    const float m20 = m[8], m21 = m[9], m22 = m[10];
    const float m30 = m[12], m31 = m[13], m32 = m[14];
    for (std::size_t i = 0; i < n; ++i) {
      const float x = px[i], y = py[i], z = pz[i];
      if constexpr (T) {
        ox[i] = m00 * x + m10 * y + m20 * z + m30;
        oy[i] = m01 * x + m11 * y + m21 * z + m31;
        oz[i] = m02 * x + m12 * y + m22 * z + m32;
      } else {
        ox[i] = m00 * x + m10 * y + m20 * z;
        oy[i] = m01 * x + m11 * y + m21 * z;
        oz[i] = m02 * x + m12 * y + m22 * z;
      }
    }
  }

  void rigid(const float* m, const float* in, float* out, std::size_t stride, std::uint32_t begin, std::uint32_t end) {
    const std::size_t n = end - begin, b = begin;
    rigid3<true>(m, in + b, in + stride + b, in + 2 * stride + b, out + b, out + stride + b, out + 2 * stride + b, n);
    rigid3<false>(m, in + 3 * stride + b, in + 4 * stride + b, in + 5 * stride + b, out + 3 * stride + b,
                  out + 4 * stride + b, out + 5 * stride + b, n);
  }

  typedef float v8 __attribute__((vector_size(32)));

  [[gnu::always_inline]] inline v8 load8(const float* p) {
    v8 r;
    __builtin_memcpy(&r, p, sizeof r);
    return r;
  }
  [[gnu::always_inline]] inline v4 lo(v8 v) { return __builtin_shufflevector(v, v, 0, 1, 2, 3); }
  [[gnu::always_inline]] inline v4 hi(v8 v) { return __builtin_shufflevector(v, v, 4, 5, 6, 7); }

  // Renormalises n normals stored as three planes (vectorised across vertices).
  inline void normalize3(float* __restrict x, float* __restrict y, float* __restrict z, std::size_t n) {
    for (std::size_t i = 0; i < n; ++i) {
      const float len2 = x[i] * x[i] + y[i] * y[i] + z[i] * z[i];
      const float inv = 1.0f / __builtin_sqrtf(len2 + 1e-30f);  // a zero normal stays zero
      x[i] *= inv;
      y[i] *= inv;
      z[i] *= inv;
    }
  }

  template <int K>
  inline void blend_k(const float* mats, const std::uint16_t* joints, const float* weights, const float* in, float* out,
                      std::size_t stride, std::uint32_t begin, std::uint32_t end) {
    for (std::uint32_t i = begin; i < end; ++i) {
      const std::uint16_t* j = joints + static_cast<std::size_t>(i - begin) * K;
      const float* w = weights + static_cast<std::size_t>(i - begin) * K;
      const float* m = mats + 16 * static_cast<std::size_t>(j[0]);
      v8 a = load8(m) * w[0], b = load8(m + 8) * w[0];
      for (int k = 1; k < K; ++k) {
        const float* mk = mats + 16 * static_cast<std::size_t>(j[k]);
        a += load8(mk) * w[k];
        b += load8(mk + 8) * w[k];
      }
      const v4 c0 = lo(a), c1 = hi(a), c2 = lo(b), c3 = hi(b);
      const v4 p = c0 * in[i] + c1 * in[stride + i] + c2 * in[2 * stride + i] + c3;
      const v4 n = c0 * in[3 * stride + i] + c1 * in[4 * stride + i] + c2 * in[5 * stride + i];
      out[i] = p[0];
      out[stride + i] = p[1];
      out[2 * stride + i] = p[2];
      out[3 * stride + i] = n[0];
      out[4 * stride + i] = n[1];
      out[5 * stride + i] = n[2];
    }
  }

  // NOLINTNEXTLINE(readability-function-size): SkinKernels' flat-array signature, the same for every instruction set
  void blend(const float* mats, const std::uint16_t* joints, const float* weights, int k, const float* in, float* out,
             std::size_t stride, std::uint32_t begin, std::uint32_t end, bool normalize) {
    switch (k) {
      case 1:
        blend_k<1>(mats, joints, weights, in, out, stride, begin, end);
        break;
      case 2:
        blend_k<2>(mats, joints, weights, in, out, stride, begin, end);
        break;
      case 3:
        blend_k<3>(mats, joints, weights, in, out, stride, begin, end);
        break;
      default:
        blend_k<4>(mats, joints, weights, in, out, stride, begin, end);
        break;
    }
    if (normalize)
      normalize3(out + 3 * stride + begin, out + 4 * stride + begin, out + 5 * stride + begin, end - begin);
  }

}  // namespace SIMHUMAN_CAT(set_, SIMHUMAN_KERNEL_SET)

SkinKernels SIMHUMAN_CAT(SIMHUMAN_KERNEL_SET, _kernels)() {
  return SkinKernels{&SIMHUMAN_CAT(set_, SIMHUMAN_KERNEL_SET)::rigid, &SIMHUMAN_CAT(set_, SIMHUMAN_KERNEL_SET)::blend};
}

}  // namespace simhuman::systems::kernels
