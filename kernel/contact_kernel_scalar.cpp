// The scalar reference contact kernel, and the ContactList's padding and FlatContacts' filling.
#include "kernel/contact_kernel_impl.hpp"

namespace vd {

namespace {
struct ScalarOps {
  using Real = double;
  using Index = std::int64_t;
  static constexpr std::size_t width = 1;
  static Index load_index(const std::int64_t* p) { return *p; }
  static Real gather(const double* base, Index i) { return base[i]; }
  static bool all_equal(Index, std::int64_t) { return true; }
  static void scatter(Real v, double* base, Index i) { base[i] = v; }
  static void store(Real v, double* p) { *p = v; }
};
}  // namespace

void ContactList::reserve(std::size_t n) {
  if (i.size() >= n) return;
  for (auto* a : {&i, &j, &k, &m}) a->resize(n);
  for (auto* a : {&fx, &fy, &fz, &ux, &uy, &uz, &overlap, &power, &nx, &ny, &nz, &elastic, &excess}) a->resize(n);
}

void FlatContacts::push(const ContactLawInput<double>& in, const Vec3& shear, const ContactCoefficients& c) {
  if (count == overlap.size()) {  // room for a whole batch more, padding included
    const std::size_t n = 2 * count + 16;
    for (auto* a : {&overlap, &r_eff, &m_eff, &m_motion, &nx, &ny, &nz, &gx, &gy, &gz, &xi_ddot_last, &a_other_last, &kn, &kt,
                    &gamma_n, &gamma_t, &mu, &sx, &sy, &sz, &fx, &fy, &fz, &ftx, &fty, &ftz, &elastic, &excess, &a_other})
      a->resize(n);
  }
  const std::size_t k = count++;
  overlap[k] = in.overlap_m; r_eff[k] = in.r_eff_m; m_eff[k] = in.m_eff_kg; m_motion[k] = in.m_motion_kg;
  nx[k] = in.n.x; ny[k] = in.n.y; nz[k] = in.n.z;
  gx[k] = in.g.x; gy[k] = in.g.y; gz[k] = in.g.z;
  xi_ddot_last[k] = in.xi_ddot_last;
  a_other_last[k] = in.a_other_last;
  kn[k] = c.kn_pa; kt[k] = c.kt_pa; gamma_n[k] = c.gamma_n; gamma_t[k] = c.gamma_t; mu[k] = c.mu;
  sx[k] = shear.x; sy[k] = shear.y; sz[k] = shear.z;
}

void ContactList::pad(std::size_t width) {
  padded_ = (count + width - 1) / width * width;
  reserve(padded_);
  for (std::size_t q = count; q < padded_; ++q) {
    i[q] = i[count - 1]; j[q] = j[count - 1]; k[q] = k[count - 1]; m[q] = m[count - 1];
  }
}

void contact_forces_scalar(const GrainState& g, const CoefficientArrays& c, double dt_s,
                         ContactList& list, ShearArrays& shear, Collision scheme) {
  if (scheme == Collision::resolved) contact_forces_impl<ScalarOps, Collision::resolved>(g, c, dt_s, list, shear);
  else contact_forces_impl<ScalarOps, Collision::verlet>(g, c, dt_s, list, shear);
}

}  // namespace vd
