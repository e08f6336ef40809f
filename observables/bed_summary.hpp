// Instantaneous bulk quantities of the bed, for the run summary and the tests.
#pragma once

#include "kernel/grains.hpp"
#include "kernel/vec3.hpp"

namespace vd {

struct BedSummary {
  double kinetic_translational_j = 0;
  double kinetic_rotational_j = 0;
  double potential_j = 0;          // -m g . r, in the gravity given
  double mean_height_m = 0;        // of the grain centres, in the frame given by z_offset
  double max_height_m = 0;
  double max_speed_m_s = 0;
};

BedSummary summarize(const GrainState& grains, const Vec3& gravity_m_s2, double z_offset_m = 0.0);

}  // namespace vd
