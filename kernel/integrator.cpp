#include "kernel/integrator.hpp"

namespace vd {

// The per-grain loops go through __restrict pointers: without them GCC cannot prove that
// the arrays do not overlap and keeps them scalar.
DriftReport kick_drift(GrainState& g, const SlotRanges& owned, double dt_s, const Vec3& gravity_m_s2,
                       bool resolved, NearBudgets& near) {
  const double dt = dt_s, half = 0.5 * dt;
  const double* __restrict fx = g.fx.data(); const double* __restrict fy = g.fy.data(); const double* __restrict fz = g.fz.data();
  const double* __restrict tx = g.tx.data(); const double* __restrict ty = g.ty.data(); const double* __restrict tz = g.tz.data();
  double* __restrict vx = g.vx.data(); double* __restrict vy = g.vy.data(); double* __restrict vz = g.vz.data();
  double* __restrict wx = g.wx.data(); double* __restrict wy = g.wy.data(); double* __restrict wz = g.wz.data();
  double* __restrict x = g.x.data(); double* __restrict y = g.y.data(); double* __restrict z = g.z.data();
  const double* __restrict xb = g.x_built.data(); const double* __restrict yb = g.y_built.data();
  const double* __restrict zb = g.z_built.data();
  const double* __restrict inv_m = g.inv_mass.data();
  const double* __restrict inv_i = g.inv_inertia.data();
  if (resolved) {
    double* __restrict ax = g.ax.data(); double* __restrict ay = g.ay.data(); double* __restrict az = g.az.data();
    const double* __restrict ex = g.excess_fx.data(); const double* __restrict ey = g.excess_fy.data();
    const double* __restrict ez = g.excess_fz.data();
    for (const auto& range : owned) {
      const std::size_t i0 = range.first, i1 = range.second;  // not bindings: clang 14 cannot use them in omp simd
#pragma omp simd
      for (std::size_t i = i0; i < i1; ++i) {
        ax[i] = (fx[i] - ex[i]) * inv_m[i]; ay[i] = (fy[i] - ey[i]) * inv_m[i]; az[i] = (fz[i] - ez[i]) * inv_m[i];
      }
    }
  }
  const double* __restrict nx = near.x.data(); const double* __restrict ny = near.y.data();
  const double* __restrict nz = near.z.data(); const double* __restrict budget = near.budget_m.data();
  double* __restrict next_budget = near.next_budget_m.data();
  double moved2 = 0;  // from x_built
  double sum = 0;     // of every position and velocity: not finite as soon as one is not
  double outrun = -1;  // the largest squared distance from the near lists' position beyond the budget
  double budget_max = 0;
  double power = 0;  // of the forces but gravity
  const Vec3 grav = gravity_m_s2;
  const double* __restrict mass = g.mass_kg.data();
  for (const auto& range : owned) {
    const std::size_t i0 = range.first, i1 = range.second;  // not bindings: clang 14 cannot use them in omp simd
#pragma omp simd reduction(max : moved2, outrun, budget_max) reduction(+ : sum, power)
    for (std::size_t i = i0; i < i1; ++i) {
      vx[i] += half * fx[i] * inv_m[i]; vy[i] += half * fy[i] * inv_m[i]; vz[i] += half * fz[i] * inv_m[i];
      wx[i] += half * tx[i] * inv_i[i]; wy[i] += half * ty[i] * inv_i[i]; wz[i] += half * tz[i] * inv_i[i];
      power += (fx[i] - mass[i] * grav.x) * vx[i] + (fy[i] - mass[i] * grav.y) * vy[i] + (fz[i] - mass[i] * grav.z) * vz[i] +
               tx[i] * wx[i] + ty[i] * wy[i] + tz[i] * wz[i];
      x[i] += dt * vx[i]; y[i] += dt * vy[i]; z[i] += dt * vz[i];
      const double dx = x[i] - xb[i], dy = y[i] - yb[i], dz = z[i] - zb[i];
      const double d2 = dx * dx + dy * dy + dz * dz;
      moved2 = moved2 > d2 ? moved2 : d2;
      sum += x[i] + y[i] + z[i] + vx[i] + vy[i] + vz[i] + wx[i] + wy[i] + wz[i];
      const double ex = x[i] - nx[i], ey = y[i] - ny[i], ez = z[i] - nz[i];
      const double beyond = ex * ex + ey * ey + ez * ez - budget[i] * budget[i];
      outrun = outrun > beyond ? outrun : beyond;
      next_budget[i] = near_budget_m(vx[i] * vx[i] + vy[i] * vy[i] + vz[i] * vz[i], dt);
      budget_max = budget_max > next_budget[i] ? budget_max : next_budget[i];
    }
  }
  DriftReport r;
  r.moved2_m2 = moved2;
  r.power_w = power;
  r.over_budget = outrun > 0;
  r.next_budget_max_m = budget_max;
  r.finite = std::isfinite(sum);
  if (!r.finite)
    for (const auto& [i0, i1] : owned)
      for (std::size_t i = i0; i < i1 && r.non_finite_slot < 0; ++i)
        if (!std::isfinite(x[i] + y[i] + z[i] + vx[i] + vy[i] + vz[i] + wx[i] + wy[i] + wz[i]))
          r.non_finite_slot = static_cast<std::int64_t>(i);
  return r;
}

void half_kick(GrainState& g, const SlotRanges& owned, double dt_s) {
  const double half = 0.5 * dt_s;
  const double* __restrict fx = g.fx.data(); const double* __restrict fy = g.fy.data(); const double* __restrict fz = g.fz.data();
  const double* __restrict tx = g.tx.data(); const double* __restrict ty = g.ty.data(); const double* __restrict tz = g.tz.data();
  double* __restrict vx = g.vx.data(); double* __restrict vy = g.vy.data(); double* __restrict vz = g.vz.data();
  double* __restrict wx = g.wx.data(); double* __restrict wy = g.wy.data(); double* __restrict wz = g.wz.data();
  const double* __restrict inv_m = g.inv_mass.data();
  const double* __restrict inv_i = g.inv_inertia.data();
  for (const auto& range : owned) {
    const std::size_t i0 = range.first, i1 = range.second;  // not bindings: clang 14 cannot use them in omp simd
#pragma omp simd
    for (std::size_t i = i0; i < i1; ++i) {
      vx[i] += half * fx[i] * inv_m[i]; vy[i] += half * fy[i] * inv_m[i]; vz[i] += half * fz[i] * inv_m[i];
      wx[i] += half * tx[i] * inv_i[i]; wy[i] += half * ty[i] * inv_i[i]; wz[i] += half * tz[i] * inv_i[i];
    }
  }
}

}  // namespace vd
