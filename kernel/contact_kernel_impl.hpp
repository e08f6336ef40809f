// The one template behind both contact kernels; included only by contact_kernel_*.cpp.
// `Ops` says how to load, gather, scatter and store a lane group of its number type.
#pragma once

#include <cmath>

#include "kernel/contact_kernel.hpp"

namespace vd {

template <class Ops, Collision scheme>
void contact_forces_impl(const GrainState& g, const CoefficientArrays& c, double dt_s,
                         ContactList& l, ShearArrays& s) {
  using B = typename Ops::Real;
  using I = typename Ops::Index;
  using std::sqrt;
  const B dt(dt_s), one(1.0);
  for (std::size_t q = 0; q < l.padded(); q += Ops::width) {
    const I i = Ops::load_index(&l.i[q]), j = Ops::load_index(&l.j[q]);
    const I k = Ops::load_index(&l.k[q]), m = Ops::load_index(&l.m[q]);
    const auto at = [](const AlignedVector<double>& a, const I& idx) { return Ops::gather(a.data(), idx); };
    const B ri = at(g.radius_m, i), rj = at(g.radius_m, j);
    const B mi = at(g.mass_kg, i), mj = at(g.mass_kg, j);
    const Vec3T<B> d{at(g.x, i) - at(g.x, j), at(g.y, i) - at(g.y, j), at(g.z, i) - at(g.z, j)};
    const B r = sqrt(dot(d, d));
    const B r_sum = ri + rj;
    const Vec3T<B> n = (one / r) * d;
    ContactLawInput<B> in;
    in.overlap_m = r_sum - r;
    in.r_eff_m = ri * rj / r_sum;
    in.m_eff_kg = mi * mj / (mi + mj);
    in.n = n;
    const Vec3T<B> w_sum{ri * at(g.wx, i) + rj * at(g.wx, j), ri * at(g.wy, i) + rj * at(g.wy, j),
                         ri * at(g.wz, i) + rj * at(g.wz, j)};
    const Vec3T<B> v_rel{at(g.vx, i) - at(g.vx, j), at(g.vy, i) - at(g.vy, j), at(g.vz, i) - at(g.vz, j)};
    in.g = v_rel - cross(w_sum, n);
    if constexpr (scheme == Collision::resolved) {
      const Vec3T<B> a_rel{at(g.ax, i) - at(g.ax, j), at(g.ay, i) - at(g.ay, j), at(g.az, i) - at(g.az, j)};
      in.xi_ddot_last = B(-1) * dot(a_rel, n);
      in.a_other_last = at(s.a_other, k);
    }
    Vec3T<B> shear{at(s.x, k), at(s.y, k), at(s.z, k)};
    // a batch of one pair of materials (all of a one-material bed's) broadcasts its
    // coefficients rather than gathering them
    const bool one_mix = Ops::all_equal(m, l.m[q]);
    const auto coefficient = [&](const AlignedVector<double>& a) { return one_mix ? B(a[l.m[q]]) : at(a, m); };
    const auto out = hertz_mindlin<scheme>(in, shear, dt, coefficient(c.kn), coefficient(c.kt), coefficient(c.gamma_n),
                                           coefficient(c.gamma_t), coefficient(c.mu));
    Ops::scatter(shear.x, s.x.data(), k);
    Ops::scatter(shear.y, s.y.data(), k);
    Ops::scatter(shear.z, s.z.data(), k);
    const Vec3T<B> u = cross(n, out.tangential);
    Ops::store(out.force.x, &l.fx[q]); Ops::store(out.force.y, &l.fy[q]); Ops::store(out.force.z, &l.fz[q]);
    Ops::store(u.x, &l.ux[q]); Ops::store(u.y, &l.uy[q]); Ops::store(u.z, &l.uz[q]);
    Ops::store(in.overlap_m, &l.overlap[q]);  // negative for a resolved pair not yet (or no longer) touching
    Ops::store(dot(out.force, in.g), &l.power[q]);
    Ops::store(out.elastic_j, &l.elastic[q]);
    if constexpr (scheme == Collision::resolved) {
      Ops::store(n.x, &l.nx[q]); Ops::store(n.y, &l.ny[q]); Ops::store(n.z, &l.nz[q]);
      Ops::store(out.excess_n, &l.excess[q]);
      Ops::scatter(out.a_other, s.a_other.data(), k);
    }
  }
}

}  // namespace vd
