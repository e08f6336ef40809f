// The probe: a rigid box that turns freely about the container's vertical axis (docs/physics.md
// section 1, the paper's blade), with its one degree of freedom integrated alongside the
// grains.
//
// The blade is fixed in the lab frame: it is mechanically isolated from the shaker, so the
// container vibrates around it and it gains energy only from grain impacts. Its state is
// the angle theta about z and the angular velocity omega; the box's own frame is the lab
// frame turned by theta, with the box centred on the axis (its length along the own x axis).
//
// Contacts are those of a grain with the closest point of the box (a face, an edge or a
// corner), through the same Hertz-Mindlin law as grain pairs with the blade as a locally
// flat, infinitely massive body (R_eff = R_i, m_eff = m_i, as the walls; docs/physics.md: the contact law).
// The blade's surface velocity omega e_z x c at the contact point c enters the relative
// velocity; the reaction -(c x F)_z on the blade is summed per partition and collected in a
// fixed order, so 1 and 2 threads give bitwise-identical results. For the resolved scheme a
// contact's other forces are those of a wall's: the grain's kept acceleration less the
// blade's at the contact point (from its kept torque, with the resolved contacts' elastic
// parts, as the grains'), extrapolated from the contact's last two evaluations; and the
// pair's normal motion has the blade's recoil in its mass, 1 / (1 / m_i + lambda^2 / I) with
// lambda = (c x n)_z (the law's damping keeps m_i).
#pragma once

#include <cstdint>
#include <limits>
#include <vector>

#include "geometry/boundary_part.hpp"
#include "kernel/contact_history.hpp"
#include "kernel/contact_kernel.hpp"
#include "kernel/engine.hpp"
#include "kernel/gap_buckets.hpp"
#include "kernel/hertz_mindlin.hpp"

namespace vd {

struct BladeShape {
  double length_m = 0.035;     // along the blade's own x axis, centred on the z axis
  double thickness_m = 0.006;  // along its own y axis
  double height_m = 0.015;     // along z
  double z_bottom_m = 0.006;   // lower edge, lab frame (the container's frame at zero phase)
  // radius of the cylinder the box sweeps as it turns: the half-diagonal of its plan
  double reach_m() const;
};

// The point of the box closest to a grain centre.
struct BladeContact {
  double distance_m;  // from the centre to the box's surface; negative if the centre is inside
  Vec3 normal;        // unit, from the surface towards the centre
  Vec3 point;         // the closest point of the surface, lab frame
};

// the box at angle theta_rad against the centre p (lab frame)
BladeContact blade_contact(const BladeShape& shape, double theta_rad, const Vec3& p);

// At each neighbour-list rebuild a partition lists the grains that may touch the blade
// before the next one: those whose centre lies within a radius plus half the skin of the
// cylinder the box sweeps as it turns (radius reach_m(), the box's z span). The blade never
// leaves that cylinder and a grain moves at most half the skin between rebuilds, so the
// bound holds whatever omega does; a bound on the blade's own travel would need the time to
// the next rebuild, which nobody knows in advance. Each step then tests only those whose
// gap to the box can have closed since the build, by the grain's displacement and the box's
// turn until then (rebuild()).
class Blade : public Boundary, public DegreesOfFreedom {
 public:
  // coefficients[m]: grain-blade coefficients for grain material m
  Blade(BladeShape shape, double moment_of_inertia_kg_m2, std::vector<ContactCoefficients> coefficients);

  void save_histories(const GrainState& grains) override;
  void rebuild(const GrainState& grains, double t_s, double skin_m, int part, const SlotRanges& owned) override;
  BoundaryReport add_forces(const GrainState& grains, ForceView f, double t_s, const ContactStep& step, int part) override;
  // velocity Verlet, staged as the grains: first half kick and drift, then the second half
  // kick with the torque at the new angle
  void kick_drift(double dt_s) override;
  void finish_step(double half_dt_s) override;
  const char* state_name() const override { return "blade"; }
  void save_state(const GrainState& grains, std::vector<double>& out) const override;
  void load_state(const GrainState& grains, StateReader& in) override;
  BoundaryWork account_previous(const GrainState& grains, double t_mid_s, double dt_s, int part) override;
  DegreesOfFreedom* degrees_of_freedom() override { return this; }
  double kinetic_energy_j() const override { return 0.5 * inertia_ * omega_ * omega_; }

  const BladeShape& shape() const { return shape_; }
  double theta() const { return theta_; }           // rad, unwrapped: the integral of omega
  double omega() const { return omega_; }           // rad/s
  double torque() const { return torque_; }         // N m about z, at the last force evaluation
  double moment_of_inertia() const { return inertia_; }
  // the angle and angular velocity to start from (a resumed run), before the first step
  void set_state(double theta_rad, double omega_rad_s);

  // the touching contacts keyed by history_key(grain id), seen last step
  ContactHistory history() const;
  std::uint64_t contacts_last_step() const;
  // the blade's own key space: no grain-pair or wall key has this high word
  static std::uint64_t history_key(GrainId id) { return (std::uint64_t{kKeyTag} << 32) | id; }

 private:
  static constexpr std::uint32_t kKeyTag = 0x00B1ADE0;
  struct Candidate {
    std::uint32_t slot;
    GrainId id;
    std::uint8_t touching;
    Vec3 shear;
    Vec3 force{}, normal{}, point{};  // of the last evaluation, for the energy budget
    // resolved: the other forces' part of the overlap's acceleration at the last evaluation
    // (ContactLawOutput::a_other); NaN if the grain did not take part then
    double a_other = std::numeric_limits<double>::quiet_NaN();
  };
  // aligned to a cache line: each thread writes its part every step (see Engine::Partition)
  // a batch entry is the index of its candidate
  struct alignas(64) Part : BoundaryPart<Candidate, std::uint32_t> {
    double theta_built_rad = 0;  // the blade's angle at the build
    double turn_rad = 0;         // largest |theta - theta_built| since
    double torque = 0;  // this partition's reaction on the blade, summed in list order
    double kept_torque = 0;  // the same with the resolved contacts' elastic force for their force
  };

  BladeShape shape_;
  double inertia_;
  std::vector<ContactCoefficients> coefficients_;
  double theta_ = 0, omega_ = 0, torque_ = 0;
  // the torque at the last evaluation with each resolved contact's elastic force in place of
  // the force it applied (GrainState::excess_f*): the resolved law's other forces
  double kept_torque_ = 0;
  Part parts_[kPartitions];
  ContactHistory saved_;  // shears in transit across a rebuild
  std::uint64_t last_step_ = 0;
};

}  // namespace vd
