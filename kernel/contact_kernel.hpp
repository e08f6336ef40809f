// The grain-grain contact kernel: Hertz-Mindlin forces over a list of touching pairs.
//
// The time step's pair work is split in three: a scalar candidate test that appends the
// touching pairs of the neighbour list to a ContactList, this kernel, which evaluates the
// contact law for all of them (and writes back their shear histories), and a scalar
// accumulation of the per-contact forces into the grains, in list order. The kernel comes
// twice from one template (contact_kernel_impl.hpp): a scalar reference, and an xsimd
// version of the width of the machine it was built for (-march=native). The list is padded
// to that width with copies of its last contact, so the SIMD loop has no tail and no masks:
// a copy recomputes an identical result and writes the same shear to the same place.
#pragma once

#include <cstdint>
#include <limits>
#include <vector>

#include "kernel/aligned.hpp"
#include "kernel/grains.hpp"
#include "kernel/hertz_mindlin.hpp"

namespace vd {

// coefficients per ordered pair of materials, flattened: index a * materials + b
struct CoefficientArrays {
  int materials = 0;
  AlignedVector<double> kn, kt, gamma_n, gamma_t, mu;
};

// per candidate pair of a neighbour list (entry k belongs to candidate k, seen from its first
// grain, the row's): the shear history, and for the resolved scheme the other forces' part
// of the overlap's acceleration at its last evaluation (NaN: not evaluated then)
struct ShearArrays {
  AlignedVector<double> x, y, z, a_other;
  void assign(std::size_t n) {
    x.assign(n, 0.0); y.assign(n, 0.0); z.assign(n, 0.0);
    a_other.assign(n, std::numeric_limits<double>::quiet_NaN());
  }
};

struct ContactList {
  // inputs: slots i (the row's grain) and j, candidate index k, coefficient index m; padded to the SIMD width
  AlignedVector<std::int64_t> i, j, k, m;
  // outputs per contact: force on i, and n x F_t (torque on grain g is -R_g n x F_t); the
  // overlap (m); the power F . g (W) of the contact force on the relative motion at the
  // contact (energy budget); the energy stored in the contact (J); and for the resolved
  // scheme the normal force's excess over its elastic part (ContactLawOutput) and the unit
  // normal n it acts along
  AlignedVector<double> fx, fy, fz, ux, uy, uz, overlap, power, nx, ny, nz, elastic, excess;
  std::size_t count = 0;

  // room for n contacts, written by index, then count set
  void reserve(std::size_t n);
  // pads the first `count` inputs to a multiple of `width` with copies of the last
  void pad(std::size_t width);
  std::size_t padded() const { return padded_; }

 private:
  std::size_t padded_ = 0;
};

// Contacts of grains with bodies flat at the contact (a wall, the blade: R_j = inf), which a
// boundary collects in its own order so that the law runs over them in SIMD lanes too: the
// resolved law is bound by the latency of its sub-steps, which lanes side by side hide.
struct FlatContacts {
  // per contact: the law's input, its coefficients, and the shear history (in and out)
  AlignedVector<double> overlap, r_eff, m_eff, m_motion, nx, ny, nz, gx, gy, gz, xi_ddot_last, a_other_last;
  AlignedVector<double> kn, kt, gamma_n, gamma_t, mu, sx, sy, sz;
  // out: the force on the grain, its tangential part, the energy stored in the contact, the
  // normal force's excess and the other forces' part (resolved)
  AlignedVector<double> fx, fy, fz, ftx, fty, ftz, elastic, excess, a_other;
  std::size_t count = 0;

  void clear() { count = 0; }
  void push(const ContactLawInput<double>& in, const Vec3& shear, const ContactCoefficients& c);
  Vec3 shear(std::size_t k) const { return {sx[k], sy[k], sz[k]}; }
  Vec3 force(std::size_t k) const { return {fx[k], fy[k], fz[k]}; }
  Vec3 tangential(std::size_t k) const { return {ftx[k], fty[k], ftz[k]}; }
};

// the law over contacts [0, count) of `c`, with xsimd (padded internally to the width)
void flat_contact_forces_simd(FlatContacts& c, double dt_s, Collision scheme);

// the lanes contact_forces_simd() takes at a time, to which the list must be padded: the
// SIMD width of the build (1 if xsimd has no vector unit for this machine), twice that for
// the resolved scheme (wide.hpp)
std::size_t simd_width(Collision scheme = Collision::verlet);

void contact_forces_scalar(const GrainState& g, const CoefficientArrays& c, double dt_s,
                           ContactList& list, ShearArrays& shear, Collision scheme = Collision::verlet);
void contact_forces_simd(const GrainState& g, const CoefficientArrays& c, double dt_s,
                         ContactList& list, ShearArrays& shear, Collision scheme = Collision::verlet);

}  // namespace vd
