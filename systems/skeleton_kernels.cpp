// Skeleton inner loops; see skeleton_kernels.hpp. Compiled once per instruction set.
//
// local_to_world first computes sin/cos of a chunk of joints' angles in one
// branch-free loop (vectorised), then multiplies each joint's rotation onto its
// parent's matrix as three plane rotations of column pairs (P·Rx·Ry·Rz) with
// 4-wide column arithmetic; the translation is p3 + (P − W)·c. The last row of
// every matrix stays exactly (0, 0, 0, 1).
#include "systems/skeleton_kernels.hpp"

#ifndef SIMHUMAN_KERNEL_SET
#define SIMHUMAN_KERNEL_SET baseline
#endif
#define SIMHUMAN_CAT2(a, b) a##b
#define SIMHUMAN_CAT(a, b) SIMHUMAN_CAT2(a, b)

namespace simhuman::systems::kernels {
namespace SIMHUMAN_CAT(skeleton_set_, SIMHUMAN_KERNEL_SET) {

  typedef float v4 __attribute__((vector_size(16)));

  [[gnu::always_inline]] inline v4 load4(const float* p) {
    v4 r;
    __builtin_memcpy(&r, p, sizeof r);
    return r;
  }
  [[gnu::always_inline]] inline void store4(float* p, v4 v) { __builtin_memcpy(p, &v, sizeof v); }

  // Cody–Waite split of pi/2 and minimax coefficients of sin and cos on [-pi/4, pi/4].
  constexpr float kTwoOverPi = 0.636619772367581343f;
  constexpr float kPio2a = 1.5703125f;
  constexpr float kPio2b = 4.837512969970703125e-4f;
  constexpr float kPio2c = 7.54978995489188216e-8f;
  constexpr float kS1 = -1.6666654611e-1f, kS2 = 8.3321608736e-3f, kS3 = -1.9515295891e-4f;
  constexpr float kC1 = 4.166664568298827e-2f, kC2 = -1.388731625493765e-3f, kC3 = 2.443315711809948e-5f;
  constexpr float kRoundMagic = 12582912.0f;  // 1.5 * 2^23: adding and subtracting rounds to nearest

  [[gnu::always_inline]] inline void sincos1(float x, float& s, float& c) {
    float fq = x * kTwoOverPi;
    fq = (fq + kRoundMagic) - kRoundMagic;
    const int q = static_cast<int>(fq);
    const float r = ((x - fq * kPio2a) - fq * kPio2b) - fq * kPio2c;
    const float r2 = r * r;
    const float sr = r + r * r2 * (kS1 + r2 * (kS2 + r2 * kS3));
    const float cr = 1.0f - 0.5f * r2 + r2 * r2 * (kC1 + r2 * (kC2 + r2 * kC3));
    const bool swap = (q & 1) != 0;
    const float s0 = swap ? cr : sr;
    const float c0 = swap ? sr : cr;
    s = (q & 2) ? -s0 : s0;
    c = ((q + 1) & 2) ? -c0 : c0;
  }

  void sincos(const float* __restrict x, float* __restrict s, float* __restrict c, std::size_t n) {
    for (std::size_t i = 0; i < n; ++i) sincos1(x[i], s[i], c[i]);
  }

  constexpr std::size_t kStack = 256;  // joints whose sin/cos fit the stack buffers

  // One joint's matrix. Inlined into both loops of local_to_world, with the root's
  // rows passed as vectors so they stay in registers.
  // NOLINTNEXTLINE(readability-function-size): the parameters are the inlined loop's state
  [[gnu::always_inline]] inline void joint(const std::int16_t* parents, const float* centres, const float* s,
                                           const float* c, v4 r0, v4 r1, v4 r2, v4 r3, float* world, std::size_t i,
                                           std::size_t k) {
    v4 p0 = r0, p1 = r1, p2 = r2, p3 = r3;
    const int par = parents[i];
    if (par >= 0) {
      const float* P = world + 16 * static_cast<std::size_t>(par);
      p0 = load4(P), p1 = load4(P + 4), p2 = load4(P + 8), p3 = load4(P + 12);
    }
    const float sa = s[3 * k], ca = c[3 * k], sb = s[3 * k + 1], cb = c[3 * k + 1];
    const float sc = s[3 * k + 2], cc = c[3 * k + 2];
    const v4 x1 = p1 * ca + p2 * sa, x2 = p2 * ca - p1 * sa;  // ·Rx
    const v4 y0 = p0 * cb - x2 * sb, y2 = p0 * sb + x2 * cb;  // ·Ry
    const v4 w0 = y0 * cc + x1 * sc, w1 = x1 * cc - y0 * sc;  // ·Rz
    const float* ce = centres + 3 * i;
    const v4 w3 = p3 + (p0 - w0) * ce[0] + (p1 - w1) * ce[1] + (p2 - y2) * ce[2];
    float* W = world + 16 * i;
    store4(W, w0);
    store4(W + 4, w1);
    store4(W + 8, y2);
    store4(W + 12, w3);
  }

  void local_to_world(const std::int16_t* parents, const float* centres, const float* angles, const float* root,
                      float* world, std::size_t from, std::size_t to, const std::uint16_t* order) {
    const v4 r0 = load4(root), r1 = load4(root + 4), r2 = load4(root + 8), r3 = load4(root + 12);
    alignas(32) float s_stack[kStack * 3], c_stack[kStack * 3];
    const std::size_t n = to - from;
    float* s = s_stack;
    float* c = c_stack;
    float* heap = nullptr;
    if (n > kStack) {
      heap = new float[6 * n];
      s = heap;
      c = heap + 3 * n;
    }
    sincos(angles + 3 * from, s, c, 3 * n);
    if (order) {
      // Whole skeleton in an order where consecutive joints rarely depend on each
      // other (by depth), so their arithmetic overlaps.
      for (std::size_t k = 0; k < n; ++k) {
        const std::size_t i = order[k];
        joint(parents, centres, s, c, r0, r1, r2, r3, world, i, i);
      }
    } else {
      for (std::size_t k = 0; k < n; ++k) joint(parents, centres, s, c, r0, r1, r2, r3, world, from + k, k);
    }
    delete[] heap;
  }

}  // namespace SIMHUMAN_CAT(skeleton_set_, SIMHUMAN_KERNEL_SET)

SkeletonKernels SIMHUMAN_CAT(SIMHUMAN_CAT(skeleton_, SIMHUMAN_KERNEL_SET), _kernels)() {
  return SkeletonKernels{&SIMHUMAN_CAT(skeleton_set_, SIMHUMAN_KERNEL_SET)::sincos,
                         &SIMHUMAN_CAT(skeleton_set_, SIMHUMAN_KERNEL_SET)::local_to_world};
}

}  // namespace simhuman::systems::kernels
