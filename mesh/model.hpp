#pragma once
// The finite-element reference model of the 2RSS+PPaP mechanism (MODEL.md, "FE reference
// model"), remeshed at every pose: beam elements for every member, the supports, pins, the
// slider at C6 and the rigid platform as fem/ constraints; static compliance and the lowest
// modes read at B, paired with the lumped modes. See docs/mesh.md.
#include <Eigen/Core>
#include <array>
#include <cstdint>
#include <memory>
#include <vector>

#include "fem/eigen_solver.hpp"
#include "fem/model.hpp"
#include "fem/static_solver.hpp"
#include "fem/status.hpp"
#include "fem/system.hpp"
#include "lumped/model.hpp"
#include "mechanism/model.hpp"
#include "mesh/options.hpp"

namespace stiffmap::mesh {

using lumped::Variant;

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

// The paper's link number (1..8) a member belongs to: the coupler halves are link 6, the cursor
// and the platform link 5.
int link_of(Member m);

struct Data;
struct Access;

struct Seconds {
  double mesh = 0;      // node layout (and, on a topology change, the fem::Model)
  double assemble = 0;  // K, M, T and the reduced K_r, M_r (System construction or update)
  double factor = 0;    // Cholesky of K_r (symbolic analysis only on a topology change)
  double statics = 0;   // the unit load cases
  double eigen = 0;     // the lowest modes (its own shift-invert factorization included)
  double total() const { return mesh + assemble + factor + statics + eigen; }
};

// One variant at one pose. Platform coordinates are (u_x m, u_y m, r_z rad) of B; without the
// passive chain r_z is held, and only the top-left 2x2 blocks / first 2 rows are meaningful
// (the rest is zero).
struct Result {
  fem::Status status;  // not ok: K_r singular or indefinite, the message says which motion
  Eigen::Vector3d deflection = Eigen::Vector3d::Zero();  // under Params' load at B
  Eigen::Matrix3d compliance = Eigen::Matrix3d::Zero();  // columns: unit F_x, F_y, M_z at B
  Eigen::Matrix3d stiffness = Eigen::Matrix3d::Zero();   // inverse of the used block
  std::vector<double> frequencies_hz;                    // k, ascending
  Eigen::MatrixXd platform_modes;      // 3 x k: B's motion in each M-normalised mode
  std::vector<double> platform_share;  // k: phi_B^T M_x(consistent) phi_B, ~1 global, ~0 local
  Eigen::MatrixXd mac_matrix;          // N x k: lumped mode i vs FE mode j, M_x-weighted
  // N x k: (phi_L,i^T M_x phi_B,j)^2 / (phi_L,i^T M_x phi_L,i) = MAC_ij times FE mode j's modal
  // mass in platform motion; the pairing score (MAC alone cannot tell a local link mode whose
  // small motion at B happens to point along a lumped mode from the global mode, docs/mesh.md).
  Eigen::MatrixXd participation;
  std::vector<int> matched_to_lumped;  // N: FE mode paired with lumped mode i, -1 if none
  std::vector<double> mac;             // N: MAC of that pair (0 if none)
  int dofs = 0;                        // reduced unknowns
  int full_dofs = 0;                   // 3 per node
  int nodes = 0;
  int elements = 0;
  bool reused = false;  // the previous pose's topology, pattern and symbolic analysis reused
  Seconds seconds;
};

// Immutable, built once: the mechanism, the lumped model in the reading used for the MAC
// weighting, the lumped model in the consistent reading (platform share), the sections.
class Model {
 public:
  explicit Model(const mechanism::Params& p, const Options& options = {},
                 const lumped::Options& lumped_options = {});

  const mechanism::Model mech;
  const Options options;
  const lumped::Model lumped;      // the caller's reading: MAC weighting
  const lumped::Model consistent;  // the consistent reading: platform share
  const Eigen::Vector3d load;      // (F_x N, F_y N, M_z N m) at B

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
  friend struct Access;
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

// Per-thread workspace: everything one pose computes, reused pose after pose.
struct Data {
  mechanism::Data mech;
  lumped::Data lumped;      // the caller's reading, when evaluate() computes it itself
  lumped::Data consistent;  // the consistent reading (platform share)
  Mesh passive, no_passive;
  Result result_passive, result_no_passive;

  Mesh& mesh(Variant v) { return v == Variant::Passive ? passive : no_passive; }
  const Mesh& mesh(Variant v) const { return v == Variant::Passive ? passive : no_passive; }
  Result& result(Variant v) { return v == Variant::Passive ? result_passive : result_no_passive; }
  const Result& result(Variant v) const {
    return v == Variant::Passive ? result_passive : result_no_passive;
  }
};

// workspace_check() of the pose; when Reachable, both variants. `lumped` is the caller's lumped
// evaluation at the same pose (its modes and M_x weight the MAC); null: evaluate() computes it
// with model.lumped into data.lumped. Returns the reason; a singular FE system is reported in
// data.result(v).status, never thrown.
mechanism::Reason evaluate(const Model& model, Data& data, const mechanism::Pose& pose,
                           const lumped::Data* lumped = nullptr);

// One variant at data.mech (a Reachable pose, data.consistent evaluated at it), lumped at the
// same pose. Returns data.result(variant).status.
fem::Status evaluate(const Model& model, Data& data, Variant variant, const lumped::Data& lumped);

// Only the mesh of one variant at data.mech (no solve): for drawing and for tests.
void build_mesh(const Model& model, Data& data, Variant variant);

// M_x-weighted modal assurance: (a^T W b)^2 / ((a^T W a)(b^T W b)).
double mac(const Eigen::VectorXd& a, const Eigen::VectorXd& b, const Eigen::MatrixXd& W);

// Greedy pairing by descending score (Result::participation), each FE mode (column) used at most
// once, pairs scoring below min_score left out: for each lumped mode (row) the FE mode paired
// with it, or -1.
std::vector<int> pair_modes(const Eigen::MatrixXd& score, double min_score = 0.0);

// A lumped mode is paired only with an FE mode carrying more than half of its modal mass: since
// the participations of one lumped mode over all FE modes sum to about 1, at most one FE mode
// can, and a lumped mode whose counterpart lies above the k computed modes stays unpaired (-1)
// instead of being given a wrong one.
inline constexpr double kMinParticipation = 0.5;

}  // namespace stiffmap::mesh
