// Writes a small H5MD file with every kind of content the runner writes (snapshots, the
// series and results tools/plot.py knows), and its XDMF companion, for check_h5md.py.
//   write_sample_h5md OUT.h5 OUT.xdmf
#include <cmath>
#include <cstdio>
#include <exception>
#include <string>
#include <vector>

#include "observables/h5md_writer.hpp"

int main(int argc, char** argv) {
  if (argc != 3) {
    std::fprintf(stderr, "usage: write_sample_h5md OUT.h5 OUT.xdmf\n");
    return 2;
  }
  try {
    vd::H5mdMetadata meta;
    meta.creator_version = "sample";
    meta.scene_file = "sample.toml";
    meta.scene_toml = "[scene]\nname = \"sample_N50\"\nseed = 1\n";
    vd::H5mdWriter w(argv[1], meta);
    constexpr int n = 50, snapshots = 5;
    vd::GrainState g;
    for (int i = 0; i < n; ++i) g.add(0.0, 0.0, 0.0, 0.002 + 1e-5 * i, 2.6e-4, 0);
    for (int k = 0; k < snapshots; ++k) {
      // positions are a function of (k, id) that check_h5md.py recomputes
      for (std::size_t s = 0; s < g.size(); ++s) {
        const double i = g.id[s];
        g.x[s] = 0.01 * std::cos(i + 0.1 * k);
        g.y[s] = 0.01 * std::sin(i + 0.1 * k);
        g.z[s] = 0.001 * i + 0.0001 * k;
        g.vx[s] = -0.1 * std::sin(i + 0.1 * k);
        g.vy[s] = 0.1 * std::cos(i + 0.1 * k);
        g.vz[s] = 0.0;
        g.wz[s] = k;
      }
      w.append_snapshot(1000 * k, 0.01 * k, g);
    }
    w.set_series_columns("energy_budget", {"wall_work_j", "dissipated_j", "kinetic_j", "potential_j"});
    for (int j = 0; j < 2000; ++j) {
      const double t = 1e-4 * j;
      const double theta_c = 0.3 * std::sin(20 * t) + t, theta_s = t, probe = 1.1 * theta_c;
      w.append_series("theta_c", 10 * j, t, &theta_c, 1, "rad");
      w.append_series("theta_s", 10 * j, t, &theta_s, 1, "rad");
      w.append_series("probe_theta", 10 * j, t, &probe, 1, "rad");
      const double e[4] = {t, 0.9 * t, 0.05 * t, 0.05 * t};
      w.append_series("energy_budget", 10 * j, t, e, 4, "J");
    }
    std::vector<double> lag, msd, msd2, f, p, u, d;
    for (int i = 0; i < 40; ++i) {
      lag.push_back(1e-4 * std::pow(10.0, i / 10.0));
      msd.push_back(lag.back() < 1e-2 ? 1e2 * lag.back() * lag.back() : 1e-2 * lag.back());
      msd2.push_back(0.5 * msd.back());
      f.push_back(0.5 * (i + 1));
      p.push_back(1.0 / (1.0 + f.back() * f.back()));
      u.push_back(-4.0 + 0.2 * i);
      d.push_back(std::exp(-0.5 * u.back() * u.back()) / std::sqrt(2 * M_PI));
    }
    w.write_result("msd/theta_c", "lag_s", lag, lag.size(), 1, "s", "lag T");
    w.write_result("msd/theta_c", "msd", msd, msd.size(), 1, "rad^2", "<(Theta_c(t+T)-Theta_c(t))^2>");
    w.write_result("msd/theta_i", "lag_s", lag, lag.size(), 1, "s", "lag T");
    w.write_result("msd/theta_i", "msd", msd2, msd2.size(), 1, "rad^2", "grain-averaged msd of theta_i");
    w.write_result("spectrum/omega_c", "frequency_hz", f, f.size(), 1, "Hz", "frequency");
    w.write_result("spectrum/omega_c", "power", p, p.size(), 1, "rad^2/s", "S(f)");
    w.write_result("displacements/theta_c_T0.01", "u", u, u.size(), 1, "1", "centred, scaled displacement");
    w.write_result("displacements/theta_c_T0.01", "density", d, d.size(), 1, "1", "probability density");
    w.flush();
    vd::write_xdmf(argv[1], argv[2], argv[1]);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "write_sample_h5md: %s\n", e.what());
    return 1;
  }
  return 0;
}
