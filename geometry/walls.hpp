// Exact analytic walls that move rigidly with the container, and their contacts.
//
// A wall is a surface with an inward normal; a grain touches it where its distance to the
// surface is below its radius. The contact law is the same function as for grain pairs,
// with the wall as a flat body of infinite radius and mass (docs/physics.md: the contact law), the wall's
// own velocity entering the relative velocity.
//
// All walls of a container share one rigid motion, the vibration z_c(t) = A sin(2 pi nu t),
// and are described in the container frame. The container's inner edges (cone-cylinder,
// lid-cylinder) are concave, so an inner grain near an edge touches each surface at its own
// closest point and both contacts are exact. The funnel apex is concave too, but there the
// closest point is a whole ring: see FunnelFloor.
#pragma once

#include <cstdint>
#include <limits>
#include <memory>
#include <variant>
#include <vector>

#include "geometry/boundary_part.hpp"
#include "kernel/contact_history.hpp"
#include "kernel/engine.hpp"
#include "kernel/gap_buckets.hpp"
#include "kernel/hertz_mindlin.hpp"

namespace vd {

// One point of a surface closest to a grain centre: distance from the centre to the surface
// (negative = centre behind it) and the unit normal pointing from the surface to the centre.
struct SurfaceContact {
  double distance_m;
  Vec3 normal;
};

// Half-space boundary: the domain is (p - point) . normal > 0.
struct PlaneWall {
  Vec3 point{0, 0, 0};
  Vec3 normal{0, 0, 1};
};

// Inside of the vertical cylinder r < radius about the z axis.
struct CylinderSideWall {
  double radius_m = 0.045;
};

// Funnel floor: the cone z = depth * r / radius with its apex at the origin, domain above.
// Within about a grain's horizontal reach of the axis a grain touches the cone around a
// ring; the ring is represented by its two points in the grain's meridional plane (the
// near and the far generatrix), each a Hertz contact. On the axis the two cancel
// sideways and push straight up; the force is finite and continuous everywhere, unlike
// LAMMPS's curvature-corrected cone, whose wall radius turns negative at the apex.
struct FunnelFloorWall {
  double depth_m = 0.0127;   // rise of the floor from the axis to the rim
  double radius_m = 0.045;   // radius of the rim
};

using WallShape = std::variant<PlaneWall, CylinderSideWall, FunnelFloorWall>;

// up to two contacts of one grain centre p (container frame) with one wall
int wall_contacts(const WallShape& wall, const Vec3& p, SurfaceContact out[2]);

struct Vibration {
  double amplitude_m = 0;
  double frequency_hz = 0;
  double offset_z(double t_s) const;
  double velocity_z(double t_s) const;
  double acceleration_z(double t_s) const;
};

// The walls of a scene. At each neighbour-list rebuild a partition lists the grains that
// may touch a wall before the next one: those within a radius plus half the skin (their
// own travel) plus twice the vibration amplitude (the wall's travel) of it. Only these are
// tested each step, each with one shear history per contact point.
class Walls : public Boundary {
 public:
  // wall_coefficients[m]: grain-wall coefficients for grain material m
  Walls(std::vector<WallShape> shapes, Vibration motion, std::vector<ContactCoefficients> wall_coefficients);

  void save_histories(const GrainState& grains) override;
  void on_permute(const std::vector<std::uint32_t>& perm) override;
  void rebuild(const GrainState& grains, double t_s, double skin_m, int part,
               const SlotRanges& owned) override;
  BoundaryReport add_forces(const GrainState& grains, ForceView f, double t_s, const ContactStep& step, int part) override;
  const char* state_name() const override { return "walls"; }
  void save_state(const GrainState& grains, std::vector<double>& out) const override;
  void load_state(const GrainState& grains, StateReader& in) override;
  BoundaryWork account_previous(const GrainState& grains, double t_mid_s, double dt_s, int part) override;

  const std::vector<WallShape>& shapes() const { return shapes_; }
  const Vibration& motion() const { return motion_; }
  // turn a wall on or off, before the first step (filling keeps the lid open)
  void set_enabled(std::size_t wall, bool on) { enabled_.at(wall) = on; }
  // the touching contacts, keyed (2 wall + contact point) << 32 | grain id, seen last step
  ContactHistory history() const;
  std::uint64_t contacts_last_step() const;

 private:
  struct Candidate {
    std::uint32_t slot, wall;
    GrainId id;
    double gap_m;  // at the build, to the nearest contact point
    std::uint8_t touching[2];
    Vec3 shear[2];  // near and far point of the funnel's apex ring; [0] for the other walls
    Vec3 force[2]{}, normal[2]{};  // of the last evaluation, for the energy budget
    // resolved: the other forces' part at the last evaluation (ContactLawOutput), NaN if none
    double a_other[2] = {std::numeric_limits<double>::quiet_NaN(), std::numeric_limits<double>::quiet_NaN()};
  };
  // a batch entry: which candidate, and which of its contact points
  struct Pending {
    std::uint32_t candidate, point;
  };
  // aligned to a cache line: each thread writes its part every step (see Engine::Partition)
  struct alignas(64) Part : BoundaryPart<Candidate, Pending> {
    double z_built_m = 0;      // the container's offset at the build
    double wall_travel_m = 0;  // largest |offset - z_built| since
  };
  static std::uint64_t key(std::size_t wall, int point, GrainId id) {
    return (static_cast<std::uint64_t>(2 * wall + point) << 32) | id;
  }
  void follow_apex_sides(Candidate& c, const Vec3& p, double slope);

  std::vector<WallShape> shapes_;
  std::vector<bool> enabled_;
  Vibration motion_;
  std::vector<ContactCoefficients> coefficients_;
  Part parts_[kPartitions];
  ContactHistory saved_;       // shears in transit across a rebuild
  std::vector<double> radial_; // per grain slot: radial direction (x, y) at its last funnel check
  std::uint64_t last_step_ = 0;
};

}  // namespace vd
