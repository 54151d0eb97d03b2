#pragma once
// The finite-element reference model of the 2RSS+PPaP mechanism (MODEL.md, "FE reference
// model"), remeshed at every pose: beam elements for every member, the supports, pins, the
// slider at C6 and the rigid platform as fem/ constraints; static compliance and the lowest
// modes read at B, and each mode's kinetic energy per member. It knows nothing of the lumped
// model it checks (the pairing with lumped modes is compare/pairing.hpp). See docs/mesh.md.
#include <Eigen/Core>
#include <array>
#include <cstdint>
#include <memory>
#include <vector>

#include "fem/certificate.hpp"
#include "fem/eigen_solver.hpp"
#include "fem/model.hpp"
#include "fem/static_solver.hpp"
#include "fem/status.hpp"
#include "fem/system.hpp"
#include "mechanism/model.hpp"
#include "mechanism/variant.hpp"
#include "mesh/options.hpp"
#include "mesh/seconds.hpp"

namespace stiffmap::mesh {

using mechanism::Variant;

// The member an element belongs to (for drawing and for tests).
enum class Member : std::uint8_t {
  Link1,
  Link2,
  Link3,
  Link4,
  Crank7,
  Crank8,
  Coupler7,  // half C7 -> C6 of link 6
  Coupler8,  // half C6 -> C8 of link 6
  Cursor,    // B -> C6, only when options.cursor == Beam
  Platform,  // B2 -> B -> B1, only when options.platform == Beam
};
inline constexpr int kMemberCount = 10;
// Row of Result::member_energy after the members': the point masses (the rigid platform's m5
// and J at B; rigid bodies and the rigid cursor carry no mass of their own).
inline constexpr int kPointMassRow = kMemberCount;

// The paper's link number (1..8) a member belongs to: the coupler halves are link 6, the cursor
// and the platform link 5.
int link_of(Member m);

struct Data;
struct Layout;
struct Stages;

// One variant at one pose. Platform coordinates are (u_x m, u_y m, r_z rad) of B; without the
// passive chain r_z is held, and only the top-left 2x2 blocks / first 2 rows are meaningful
// (the rest is zero).
struct Result {
  fem::Status status;  // not ok: K_r singular or indefinite, the message says which motion
  Eigen::Vector3d deflection = Eigen::Vector3d::Zero();  // under Params' load at B
  Eigen::Matrix3d compliance = Eigen::Matrix3d::Zero();  // columns: unit F_x, F_y, M_z at B
  Eigen::Matrix3d stiffness = Eigen::Matrix3d::Zero();   // inverse of the used block
  // With Options::static_mass: U^T M U of the static deflection shapes U (unit F_x, F_y, M_z at
  // B; top-left block without the chain). The Guyan mass at B is stiffness * this * stiffness.
  Eigen::Matrix3d static_mass = Eigen::Matrix3d::Zero();
  std::vector<double> frequencies_hz;  // k, ascending
  Eigen::MatrixXd platform_modes;      // 3 x k: B's motion in each M-normalised mode
  // (kMemberCount + 1) x k: the share of mode j's kinetic energy (phi^T M phi = 1) carried by
  // the elements of member m (sum of phi_e^T M_e phi_e), row static_cast<int>(m); the last row
  // (kPointMassRow) is the point masses'. Each column sums to 1 up to round-off. A member
  // without elements in this variant or configuration has a zero row.
  Eigen::MatrixXd member_energy;
  int dofs = 0;       // reduced unknowns
  int full_dofs = 0;  // 3 per node
  int nodes = 0;
  int elements = 0;
  bool reused = false;  // the previous pose's topology, pattern and symbolic analysis reused
  // The eigen solve's Sturm count and mode residuals, and the statics' residual (fem's bounds;
  // docs/mesh.md). Filled whenever status is ok; a result that is not certified keeps its
  // numbers, and certificate.reason() says why.
  fem::Certificate certificate;
  // With a frequency bound (Options::modes_below_hz or evaluate's): the Sturm count of the modes
  // below it, before the floor of 3 and the cap Options::modes_max; -1 for a fixed count.
  int modes_below = -1;
  Seconds seconds;
};

// Immutable, built once: the mechanism, the options, the sections, the load.
class Model {
 public:
  explicit Model(const mechanism::Params& p, const Options& options = {});

  const mechanism::Model mech;
  const Options options;
  const Eigen::Vector3d load;  // (F_x N, F_y N, M_z N m) at B

  // Elements of a member of this length (elements_per_link, or ceil(length / element_length)).
  int elements_for(double length) const;
  const fem::Section& section(Member m) const { return sections_[static_cast<int>(m)]; }

 private:
  std::vector<fem::Section> sections_;
};

// The FE state of one variant, kept from pose to pose (one per thread). Read-only to callers:
// the mesh (fem_model().nodes(), beams(), element_member()), and the solutions at every node.
class Mesh {
 public:
  Mesh();
  ~Mesh();
  Mesh(Mesh&&) noexcept;
  Mesh& operator=(Mesh&&) noexcept;

  const fem::Model& fem_model() const { return fem_; }
  const fem::System& system() const { return *system_; }
  bool built() const { return system_ != nullptr; }
  // Member of beam e of fem_model().beams().
  Member element_member(int e) const { return members_[e]; }
  // Full-DOF displacements (3 per node, node order of fem_model()) under the unit load
  // cases F_x, F_y[, M_z] at B, and the M-normalised mode shapes, one column each.
  const Eigen::MatrixXd& unit_displacements() const { return U_; }
  const Eigen::MatrixXd& mode_shapes() const { return modes_full_; }
  const fem::Modes& modes() const { return modes_; }
  const fem::StaticSolver& static_solver() const { return statics_; }
  const fem::EigenSolver& eigen_solver() const {
    return eigen_;
  }  // reduced, as the eigen solver gave them
  int node_B() const { return node_B_; }
  // Node at joint or member end, for tests: the first and last node of member m.
  int first_node(Member m) const { return ends_[static_cast<int>(m)][0]; }
  int last_node(Member m) const { return ends_[static_cast<int>(m)][1]; }
  // Elements of every member at the last build (the topology key).
  const std::vector<int>& counts() const { return counts_; }
  // The next solve starts cold: a map's results must not depend on which pose a thread did last.
  void clear_warm_start() { warm_.resize(0, 0); }

 private:
  friend struct Layout;
  friend struct Stages;
  fem::Model fem_;
  std::unique_ptr<fem::System> system_;
  fem::StaticSolver statics_;
  fem::EigenSolver eigen_;
  fem::Modes modes_;
  Eigen::MatrixXd warm_;  // previous reduced modes (warm start)
  Eigen::MatrixXd F_, U_, modes_full_;
  std::vector<Member> members_;
  std::vector<int> counts_, scratch_counts_;
  std::vector<std::array<int, 2>> ends_;
  std::vector<Eigen::Vector2d> positions_;
  int node_B_ = 0;
  int slider_ = -1;
};

// Per-thread workspace: one Mesh and one Result per variant, reused pose after pose.
struct Data {
  Mesh passive, no_passive;
  Result result_passive, result_no_passive;

  Mesh& mesh(Variant v) { return v == Variant::Passive ? passive : no_passive; }
  const Mesh& mesh(Variant v) const { return v == Variant::Passive ? passive : no_passive; }
  Result& result(Variant v) { return v == Variant::Passive ? result_passive : result_no_passive; }
  const Result& result(Variant v) const {
    return v == Variant::Passive ? result_passive : result_no_passive;
  }
};

// One variant at `pose`, whose inverse kinematics the caller has solved (a Reachable
// mechanism::workspace_check; nothing is solved again here). Fills data.result(variant) and
// returns its status: a singular FE system is reported there, never thrown.
fem::Status evaluate(const Model& model, Data& data, const mechanism::Data& pose, Variant variant);
// The same with the modes below `modes_below_hz` (> 0; Options::modes_below_hz for this pose only,
// at least 3, at most Options::modes_max when > 0).
fem::Status evaluate(const Model& model, Data& data, const mechanism::Data& pose, Variant variant,
                     double modes_below_hz);

// Only the mesh of one variant at `pose` (no solve): for drawing and for tests.
void build_mesh(const Model& model, Data& data, const mechanism::Data& pose, Variant variant);

}  // namespace stiffmap::mesh
