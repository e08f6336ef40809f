// The xsimd contact kernel, at the widest double batch of the build's target (AVX-512 on
// the development machine: 8 lanes). Gathers are no faster than scalar loads on this core
// (docs/performance.md); the gain is in the square roots, divisions and the law's arithmetic.
#include <xsimd/xsimd.hpp>

// GCC 12's AVX-512 intrinsics pass _mm512_undefined_pd() (self-initialized on purpose) as
// the unused merge source of unmasked operations, and -Wuninitialized reports it where they
// are inlined (GCC bug 105593, fixed in 13)
#if defined(__GNUC__) && !defined(__clang__) && __GNUC__ == 12
#pragma GCC diagnostic ignored "-Wuninitialized"
#endif

#include "kernel/contact_kernel_impl.hpp"
#include "kernel/wide.hpp"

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
  static bool all_equal(const Index& i, std::int64_t first) { return xsimd::all(i == Index(first)); }
};

// two batches at a time (wide.hpp), for the resolved law
struct WideOps {
  using Real = Wide<SimdOps::Real>;
  using Index = Wide<SimdOps::Index>;
  static constexpr std::size_t width = 2 * SimdOps::width;
  static Index load_index(const std::int64_t* p) {
    return {SimdOps::load_index(p), SimdOps::load_index(p + SimdOps::width)};
  }
  static Real gather(const double* base, const Index& i) { return {SimdOps::gather(base, i.lo), SimdOps::gather(base, i.hi)}; }
  static void scatter(const Real& v, double* base, const Index& i) {
    SimdOps::scatter(v.lo, base, i.lo);
    SimdOps::scatter(v.hi, base, i.hi);
  }
  static void store(const Real& v, double* p) {
    SimdOps::store(v.lo, p);
    SimdOps::store(v.hi, p + SimdOps::width);
  }
  static bool all_equal(const Index& i, std::int64_t first) {
    return SimdOps::all_equal(i.lo, first) && SimdOps::all_equal(i.hi, first);
  }
};
}  // namespace

std::size_t simd_width(Collision scheme) { return scheme == Collision::resolved ? WideOps::width : SimdOps::width; }

namespace {
template <Collision scheme>
void flat_contacts_impl(FlatContacts& c, double dt_s) {
  using B = SimdOps::Real;
  constexpr std::size_t w = SimdOps::width;
  // pad to the width with copies of the last contact: the lanes compute, nothing reads them
  const std::size_t padded = (c.count + w - 1) / w * w;
  for (auto* a : {&c.overlap, &c.r_eff, &c.m_eff, &c.m_motion, &c.nx, &c.ny, &c.nz, &c.gx, &c.gy, &c.gz, &c.xi_ddot_last,
                  &c.a_other_last, &c.kn, &c.kt, &c.gamma_n, &c.gamma_t, &c.mu, &c.sx, &c.sy, &c.sz})
    for (std::size_t k = c.count; k < padded; ++k) (*a)[k] = (*a)[c.count - 1];
  const auto load = [](const AlignedVector<double>& a, std::size_t k) { return B::load_aligned(&a[k]); };
  const B dt(dt_s);
  for (std::size_t k = 0; k < padded; k += w) {
    ContactLawInput<B> in;
    in.overlap_m = load(c.overlap, k);
    in.r_eff_m = load(c.r_eff, k);
    in.m_eff_kg = load(c.m_eff, k);
    in.m_motion_kg = load(c.m_motion, k);
    in.n = {load(c.nx, k), load(c.ny, k), load(c.nz, k)};
    in.g = {load(c.gx, k), load(c.gy, k), load(c.gz, k)};
    in.xi_ddot_last = load(c.xi_ddot_last, k);
    in.a_other_last = load(c.a_other_last, k);
    Vec3T<B> shear{load(c.sx, k), load(c.sy, k), load(c.sz, k)};
    const auto out = hertz_mindlin<scheme>(in, shear, dt, load(c.kn, k), load(c.kt, k), load(c.gamma_n, k),
                                           load(c.gamma_t, k), load(c.mu, k));
    shear.x.store_aligned(&c.sx[k]); shear.y.store_aligned(&c.sy[k]); shear.z.store_aligned(&c.sz[k]);
    out.force.x.store_aligned(&c.fx[k]); out.force.y.store_aligned(&c.fy[k]); out.force.z.store_aligned(&c.fz[k]);
    out.tangential.x.store_aligned(&c.ftx[k]); out.tangential.y.store_aligned(&c.fty[k]);
    out.tangential.z.store_aligned(&c.ftz[k]);
    out.elastic_j.store_aligned(&c.elastic[k]);
    out.excess_n.store_aligned(&c.excess[k]);
    out.a_other.store_aligned(&c.a_other[k]);
  }
}
}  // namespace

void flat_contact_forces_simd(FlatContacts& c, double dt_s, Collision scheme) {
  if (c.count == 0) return;
  if (scheme == Collision::resolved) flat_contacts_impl<Collision::resolved>(c, dt_s);
  else flat_contacts_impl<Collision::verlet>(c, dt_s);
}

void contact_forces_simd(const GrainState& g, const CoefficientArrays& c, double dt_s,
                         ContactList& list, ShearArrays& shear, Collision scheme) {
  if (scheme == Collision::resolved) contact_forces_impl<WideOps, Collision::resolved>(g, c, dt_s, list, shear);
  else contact_forces_impl<SimdOps, Collision::verlet>(g, c, dt_s, list, shear);
}

}  // namespace vd
