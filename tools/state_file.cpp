#include "tools/state_file.hpp"

#include <fmt/format.h>

#include <cmath>

#include "observables/h5.hpp"

namespace vd {

void write_state(std::int64_t parent, const GrainState& g, double t_s, std::uint64_t step,
                 const std::vector<std::string>& material_names, const Blade* blade) {
  // rows in permanent-id order, so that files compare independently of the Morton order
  const std::size_t n = g.size();
  std::vector<double> pos(3 * n), vel(3 * n), spin(3 * n), radius(n), mass(n);
  std::vector<std::int64_t> id(n), material(n);
  for (std::size_t k = 0; k < n; ++k) {
    const std::size_t i = g.slot_of_id[k];
    pos[3 * k] = g.x[i]; pos[3 * k + 1] = g.y[i]; pos[3 * k + 2] = g.z[i];
    vel[3 * k] = g.vx[i]; vel[3 * k + 1] = g.vy[i]; vel[3 * k + 2] = g.vz[i];
    spin[3 * k] = g.wx[i]; spin[3 * k + 1] = g.wy[i]; spin[3 * k + 2] = g.wz[i];
    radius[k] = g.radius_m[i];
    mass[k] = g.mass_kg[i];
    id[k] = g.id[i];
    material[k] = g.material[i];
  }
  h5::Handle grp = h5::create_group(parent, "state");
  h5::write_attribute(grp.id(), "time_s", t_s);
  h5::write_attribute(grp.id(), "step", static_cast<std::int64_t>(step));
  h5::write_dataset(grp.id(), "id", id);
  h5::write_dataset(grp.id(), "position_m", pos, n, 3);
  h5::write_dataset(grp.id(), "velocity_m_s", vel, n, 3);
  h5::write_dataset(grp.id(), "spin_rad_s", spin, n, 3);
  h5::write_dataset(grp.id(), "radius_m", radius, n);
  h5::write_dataset(grp.id(), "mass_kg", mass, n);
  h5::write_dataset(grp.id(), "material", material);
  {  // the materials by name: a scene that reads the state back maps them onto its own
    h5::Handle m = h5::open_dataset(grp.id(), "material");
    h5::write_attribute(m.id(), "names", material_names);
  }
  // each dataset's SI unit, as the H5MD groups carry theirs (the names say it too)
  for (const auto& [name, unit] : {std::pair<const char*, const char*>{"position_m", "m"}, {"velocity_m_s", "m s-1"},
                                   {"spin_rad_s", "rad s-1"}, {"radius_m", "m"}, {"mass_kg", "kg"}})
    h5::write_attribute(h5::open_dataset(grp.id(), name).id(), "unit_si", std::string(unit));
  if (blade) {
    h5::Handle b = h5::create_group(grp.id(), "blade");
    h5::write_attribute(b.id(), "theta_rad", blade->theta());
    h5::write_attribute(b.id(), "omega_rad_s", blade->omega());
  }
}

std::vector<ExplicitGrain> read_state_grains(const std::string& path, const std::vector<std::string>& scene_materials,
                                             double& time_s, std::optional<BladeState>* blade) {
  try {
    h5::Handle file = h5::open_file_read(path);
    if (!h5::exists(file.id(), "state"))
      throw SceneError(fmt::format("{}: no /state group: not a file written by vibrodem fill or run", path));
    h5::Handle grp = h5::open_group(file.id(), "state");
    time_s = h5::read_double_attribute(grp.id(), "time_s");
    if (!std::isfinite(time_s)) throw SceneError(fmt::format("{}: /state time_s = {}: must be finite", path, time_s));
    // every dataset's shape checked before a value is used
    std::size_t n = 0;
    const auto read = [&](const char* name, std::size_t want_cols) {
      if (!h5::exists(grp.id(), name)) throw SceneError(fmt::format("{}: /state/{}: missing", path, name));
      std::size_t rows = 0, cols = 0;
      std::vector<double> v = h5::read_dataset(grp.id(), name, rows, cols);
      if (n == 0) n = rows;
      if (rows != n || cols != want_cols || rows == 0)
        throw SceneError(fmt::format("{}: /state/{}: shape {} x {}, expected {} x {} (one row per grain)", path, name, rows,
                                     cols, n, want_cols));
      return v;
    };
    const auto pos = read("position_m", 3), vel = read("velocity_m_s", 3), spin = read("spin_rad_s", 3);
    const auto radius = read("radius_m", 1), mass = read("mass_kg", 1), material = read("material", 1);
    h5::Handle mat = h5::open_dataset(grp.id(), "material");
    if (!h5::has_attribute(mat.id(), "names"))
      throw SceneError(fmt::format("{}: /state/material has no attribute names (the materials by index): written by an "
                                   "older vibrodem; fill the bed again", path));
    const std::vector<std::string> names = h5::read_string_array_attribute(mat.id(), "names");
    std::vector<int> scene_id(names.size(), -1);  // the file's material index -> the scene's
    for (std::size_t k = 0; k < names.size(); ++k) {
      const auto it = std::find(scene_materials.begin(), scene_materials.end(), names[k]);
      if (it != scene_materials.end()) scene_id[k] = static_cast<int>(it - scene_materials.begin());
    }
    if (blade && h5::exists(grp.id(), "blade")) {
      h5::Handle b = h5::open_group(grp.id(), "blade");
      const BladeState st{h5::read_double_attribute(b.id(), "theta_rad"), h5::read_double_attribute(b.id(), "omega_rad_s")};
      if (!std::isfinite(st.theta_rad) || !std::isfinite(st.omega_rad_s))
        throw SceneError(fmt::format("{}: /state/blade: non-finite angle or angular velocity", path));
      *blade = st;
    }
    std::vector<ExplicitGrain> out(n);
    for (std::size_t i = 0; i < n; ++i) {
      for (double v : {pos[3 * i], pos[3 * i + 1], pos[3 * i + 2], vel[3 * i], vel[3 * i + 1], vel[3 * i + 2], spin[3 * i],
                       spin[3 * i + 1], spin[3 * i + 2], radius[i], mass[i]})
        if (!std::isfinite(v)) throw SceneError(fmt::format("{}: /state: grain {} has a non-finite value", path, i));
      if (!(radius[i] > 0) || !(mass[i] > 0))
        throw SceneError(fmt::format("{}: /state: grain {}: radius {} m and mass {} kg must be > 0", path, i, radius[i], mass[i]));
      const double m = material[i];
      if (!(m >= 0 && m < static_cast<double>(names.size()) && m == std::floor(m)))
        throw SceneError(fmt::format("{}: /state/material: grain {} has material index {}, the file names {}", path, i, m,
                                     names.size()));
      const int id = scene_id[static_cast<std::size_t>(m)];
      if (id < 0)
        throw SceneError(fmt::format("{}: /state: grain {} is of material \"{}\", which the scene's [materials] do not have",
                                     path, i, names[static_cast<std::size_t>(m)]));
      out[i].position = {pos[3 * i], pos[3 * i + 1], pos[3 * i + 2]};
      out[i].velocity = {vel[3 * i], vel[3 * i + 1], vel[3 * i + 2]};
      out[i].spin = {spin[3 * i], spin[3 * i + 1], spin[3 * i + 2]};
      out[i].diameter_m = 2 * radius[i];
      out[i].mass_kg = mass[i];
      out[i].material = id;
    }
    return out;
  } catch (const h5::Error& e) {
    throw SceneError(fmt::format("{}: cannot read the state: {}", path, e.what()));
  }
}

}  // namespace vd
