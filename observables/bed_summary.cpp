#include "observables/bed_summary.hpp"

#include <algorithm>
#include <cmath>

namespace vd {

BedSummary summarize(const GrainState& g, const Vec3& gravity_m_s2, double z_offset_m) {
  BedSummary s;
  if (g.size() == 0) return s;
  s.max_height_m = -INFINITY;
  for (std::size_t i = 0; i < g.size(); ++i) {
    const double v2 = g.vx[i] * g.vx[i] + g.vy[i] * g.vy[i] + g.vz[i] * g.vz[i];
    s.kinetic_translational_j += translational_energy_j(g, i);
    s.kinetic_rotational_j += rotational_energy_j(g, i);
    s.potential_j -= g.mass_kg[i] * (gravity_m_s2.x * g.x[i] + gravity_m_s2.y * g.y[i] + gravity_m_s2.z * g.z[i]);
    const double h = g.z[i] - z_offset_m;
    s.mean_height_m += h;
    s.max_height_m = std::max(s.max_height_m, h);
    s.max_speed_m_s = std::max(s.max_speed_m_s, std::sqrt(v2));
  }
  s.mean_height_m /= static_cast<double>(g.size());
  return s;
}

}  // namespace vd
