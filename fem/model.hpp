#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <initializer_list>
#include <vector>

#include "fem/element.hpp"

namespace stiffmap::fem {

enum class Dof : int { Ux = 0, Uy = 1, Rz = 2 };
inline constexpr int kDofsPerNode = 3;

struct DofRef {
  int node = 0;
  Dof dof = Dof::Ux;
};

struct Node {
  double x = 0.0;
  double y = 0.0;
};

struct Beam {
  int n1 = 0;
  int n2 = 0;
  int section = 0;
  BeamTheory theory = BeamTheory::EulerBernoulli;
};

struct PointMass {
  int node = 0;
  double m = 0.0;  // translational mass [kg], on u_x and u_y
  double J = 0.0;  // rotary inertia [kg m^2], on r_z
};

struct GroundSpring {
  int node = 0;
  double kx = 0.0;  // [N/m]
  double ky = 0.0;  // [N/m]
  double kr = 0.0;  // torsional [N m/rad]
};

// slave DOF = sum_i coefficient_i * master DOF_i. A master may itself be a slave (chains are
// resolved), never the slave itself (cycles are rejected).
struct MultiPointConstraint {
  DofRef slave;
  std::vector<DofRef> masters;
  std::vector<double> coefficients;
};

// slave translation = master translation + s * direction (s is a new unknown, the slide);
// the translation normal to `direction` and the rotation are shared.
struct Slider {
  int master = 0;
  int slave = 0;
  Eigen::Vector2d direction{1.0, 0.0};
};

// Slave nodes carried rigidly by the master node: u_s = u_m + th_m e_z x (x_s - x_m), th_s = th_m.
// The offsets are taken from the current node coordinates at every update.
struct RigidBody {
  int master = 0;
  std::vector<int> slaves;
};

// Topology (what is connected to what, which DOF is constrained how) plus the values of one
// configuration (coordinates, sections, masses, springs, slider directions, MPC coefficients).
// Methods that add things change the topology and its fingerprint topology_version(); set_* only
// change values, so a System built from the model stays valid and is refreshed by update().
class Model {
 public:
  int add_node(double x, double y);
  int add_section(const Section& s);
  int add_beam(int n1, int n2, int section, BeamTheory theory = BeamTheory::EulerBernoulli);
  int add_point_mass(int node, double m, double J = 0.0);
  int add_ground_spring(int node, double kx, double ky, double kr);
  void fix(int node, Dof dof);
  void fix_node(int node);          // u_x, u_y and r_z
  void fix_translations(int node);  // a pin to ground
  int add_constraint(DofRef slave, std::vector<DofRef> masters, std::vector<double> coefficients);
  void add_pin(int master, int slave);  // shared translations, independent rotations
  int add_slider(int master, int slave, const Eigen::Vector2d& direction);
  int add_rigid_body(int master, std::vector<int> slaves);

  void set_node_position(int node, double x, double y);
  void set_section(int id, const Section& s);
  void set_point_mass(int id, double m, double J);
  void set_ground_spring(int id, double kx, double ky, double kr);
  void set_constraint_coefficients(int id, const std::vector<double>& coefficients);
  void set_slider_direction(int id, const Eigen::Vector2d& direction);
  MassKind mass_kind = MassKind::Consistent;  // value, may change between updates

  int num_nodes() const { return static_cast<int>(nodes_.size()); }
  int num_dofs() const { return kDofsPerNode * num_nodes(); }
  int dof(int node, Dof d) const;  // index in the full DOF vector: 3 node + (ux 0, uy 1, rz 2)
  int dof(DofRef r) const { return dof(r.node, r.dof); }

  const std::vector<Node>& nodes() const { return nodes_; }
  const std::vector<Section>& sections() const { return sections_; }
  const std::vector<Beam>& beams() const { return beams_; }
  const std::vector<PointMass>& point_masses() const { return point_masses_; }
  const std::vector<GroundSpring>& ground_springs() const { return springs_; }
  const std::vector<int>& fixed_dofs() const { return fixed_; }
  const std::vector<MultiPointConstraint>& constraints() const { return mpcs_; }
  const std::vector<Slider>& sliders() const { return sliders_; }
  const std::vector<RigidBody>& rigid_bodies() const { return rigid_bodies_; }
  const std::vector<std::pair<int, int>>& pins() const { return pins_; }
  std::uint64_t topology_version() const { return version_; }

 private:
  void check_node(int node) const;
  void mix(std::initializer_list<std::int64_t> values);
  std::vector<Node> nodes_;
  std::vector<Section> sections_;
  std::vector<Beam> beams_;
  std::vector<PointMass> point_masses_;
  std::vector<GroundSpring> springs_;
  std::vector<int> fixed_;
  std::vector<MultiPointConstraint> mpcs_;
  std::vector<std::pair<int, int>> pins_;
  std::vector<Slider> sliders_;
  std::vector<RigidBody> rigid_bodies_;
  std::uint64_t version_ = 0x9e3779b97f4a7c15ULL;
};

}  // namespace stiffmap::fem
