// The xsimd contact kernel, at the widest double batch of the build's target (AVX-512 on
// the development machine: 8 lanes). Gathers are no faster than scalar loads on this core
// (MACHINE.md); the gain is in the square roots, divisions and the law's arithmetic.
#include <xsimd/xsimd.hpp>

#include "kernel/contact_kernel_impl.hpp"

namespace vd {

namespace {
struct SimdOps {
  using Real = xsimd::batch<double>;
  using Index = xsimd::batch<std::int64_t>;
  static_assert(Real::size == Index::size, "index and value batches must have the same lanes");
  static constexpr std::size_t width = Real::size;
  static Index load_index(const std::int64_t* p) { return Index::load_aligned(p); }
#if XSIMD_WITH_AVX512F
  // xsimd 8.1 gathers lane by lane through a recursive template that GCC does not inline;
  // the AVX-512 instructions are one call each
  static Real gather(const double* base, const Index& i) { return _mm512_i64gather_pd(i, base, 8); }
  static void scatter(const Real& v, double* base, const Index& i) { _mm512_i64scatter_pd(base, i, v, 8); }
#else
  static Real gather(const double* base, const Index& i) { return Real::gather(base, i); }
  static void scatter(const Real& v, double* base, const Index& i) { v.scatter(base, i); }
#endif
  static void store(const Real& v, double* p) { v.store_aligned(p); }
};
}  // namespace

std::size_t simd_width() { return SimdOps::width; }

void contact_forces_simd(const GrainState& g, const CoefficientArrays& c, double dt_s,
                         ContactList& list, ShearArrays& shear, Collision scheme) {
  if (scheme == Collision::resolved) contact_forces_impl<SimdOps, Collision::resolved>(g, c, dt_s, list, shear);
  else contact_forces_impl<SimdOps, Collision::verlet>(g, c, dt_s, list, shear);
}

}  // namespace vd
