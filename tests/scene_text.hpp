// Scene text shared by the tests that write scene files: the paper's steel grains in a
// Plexiglas container (docs/physics.md: the contact law), materials and contact coefficients.
#pragma once

#include <string>

namespace vd::testing {

inline const std::string kSteelInPlexiglas = R"([materials.steel]
youngs_modulus_pa = 210e6
poisson_ratio = 0.293

[materials.plexiglas]
youngs_modulus_pa = 33e6
poisson_ratio = 0.370

[[contact]]
between = ["steel", "steel"]
kn_pa = 153e6
kt_pa = 355e6
gamma_n_per_s_m = 3e4
gamma_t_per_s_m = 1e4
mu = 0.5

[[contact]]
between = ["steel", "plexiglas"]
kn_pa = 61.1e6
kt_pa = 132e6
gamma_n_per_s_m = 3e7
gamma_t_per_s_m = 1e5
mu = 0.5
)";

}  // namespace vd::testing
