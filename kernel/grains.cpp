#include "kernel/grains.hpp"

#include <algorithm>
#include <stdexcept>

namespace vd {

std::uint32_t GrainState::add(double px, double py, double pz, double radius, double mass,
                              int mat) {
  const auto slot = static_cast<std::uint32_t>(size());
  for_each_array([](auto& a) { a.emplace_back(); });
  x[slot] = px; y[slot] = py; z[slot] = pz;
  x_built[slot] = px; y_built[slot] = py; z_built[slot] = pz;
  radius_m[slot] = radius;
  mass_kg[slot] = mass;
  inv_mass[slot] = 1.0 / mass;
  inv_inertia[slot] = 1.0 / (0.4 * mass * radius * radius);  // solid sphere
  material[slot] = mat;
  id[slot] = slot;
  slot_of_id.push_back(slot);
  return slot;
}

void GrainState::permute(const std::vector<std::uint32_t>& perm) {
  if (perm.size() != size()) throw std::logic_error("GrainState::permute: size mismatch");
  for_each_array([&](auto& a) {
    auto old = a;
    for (std::size_t s = 0; s < perm.size(); ++s) a[s] = old[perm[s]];
  });
  for (std::size_t s = 0; s < size(); ++s) slot_of_id[id[s]] = static_cast<std::uint32_t>(s);
}

}  // namespace vd
