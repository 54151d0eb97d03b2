#include "io/calculix.hpp"

#include <cmath>
#include <cstdio>
#include <map>
#include <set>
#include <stdexcept>
#include <string>
#include <vector>

#include "mechanism/kinematics.hpp"

namespace stiffmap::io {
namespace {

// One term of a *EQUATION: ccx node, ccx DOF (1-3 translations, 4-6 rotations), coefficient.
struct Term {
  int node;
  int dof;
  double c;
};

// ccx reads a field of at most 20 characters: 13 significant digits fit any sign and exponent
// ("-1.234567890123e-17" is 19); relative rounding 5e-14.
std::string num(double v) {
  char b[32];
  std::snprintf(b, sizeof b, "%.13g", v);
  return b;
}

class Writer {
 public:
  Writer(const mesh::Model& model, const mesh::Mesh& mesh, mechanism::Variant variant,
         const CalculixOptions& options)
      : model_(model), mesh_(mesh), f_(mesh.fem_model()), variant_(variant), o_(options) {}

  CalculixDeck write() {
    check();
    classify();
    CalculixDeck deck;
    // The equations first, into their own text: they say which beam nodes need a knot.
    std::swap(s_, equations_);
    constraints();
    std::swap(s_, equations_);
    make_stubs();
    heading();
    nodes();
    elements();
    sections();
    s_ += equations_;
    boundaries();
    deck.node_B = mesh_.node_B() + 1;
    deck.node_rotation = theta_node_of_B();
    steps(deck);
    deck.text = std::move(s_);
    deck.modes = o_.modes;
    return deck;
  }

 private:
  const mesh::Model& model_;
  const mesh::Mesh& mesh_;
  const fem::Model& f_;
  mechanism::Variant variant_;
  const CalculixOptions& o_;
  std::string s_;

  std::vector<bool> beam_node_;  // fem node carries a beam (ccx expands it)
  // The rotation held at a beam node against torsion: 4 (about x) where its beam runs closer to
  // x, else 5. Holding both with z makes ccx's cascade fail on inclined beams (quirk 2).
  std::vector<int> torsion_dof_;
  std::vector<int> rigid_of_;         // fem node -> rigid body it is a slave of, or -1
  std::map<int, int> rotation_node_;  // rigid-body master without rotations -> ccx node
  struct Extra {
    double x, y;
    int master;  // fem node whose rigid body carries it
    double m;
  };
  std::vector<Extra> extra_;  // point masses split in two to carry a rotary inertia
  int next_node_ = 0;
  std::string equations_;
  // Beam nodes whose rotation r_z enters an equation. ccx ignores a beam node's rotational DOF in
  // *EQUATION unless the node is a knot, and it makes a knot only where beams meet at an angle
  // (quirk 3): each such node gets a massless stub beam across its member, free at its far end.
  std::set<int> knot_;
  struct Stub {
    int node;     // fem node
    int end;      // ccx node of the free end
    double x, y;  // the free end
    int section;  // fem section of the member it crosses
    int torsion;  // DOF held at the free end against torsion (4 or 5)
  };
  std::vector<Stub> stubs_;
  int first_extra_ = 0;  // ccx node of the first point-mass half

  void line(const std::string& t) {
    s_ += t;
    s_ += '\n';
  }

  void check() const {
    if (!mesh_.built())
      throw std::invalid_argument("calculix_deck: the mesh is not built (mesh::build_mesh first)");
    if (o_.modes < 1)
      throw std::invalid_argument("calculix_deck: modes must be >= 1, got " +
                                  std::to_string(o_.modes));
    if (f_.mass_kind != fem::MassKind::Consistent)
      throw std::invalid_argument(
          "fe.mass = \"lumped\" cannot be exported: CalculiX's expanded B31 beams carry their "
          "consistent mass (use fe.mass = \"consistent\")");
    if (!f_.ground_springs().empty())
      throw std::invalid_argument(
          "actuators.stiffness_Nm_per_rad is finite: a torsional spring at O1, O2 is not "
          "exported (use the locked actuators, inf)");
  }

  void classify() {
    const int n = f_.num_nodes();
    beam_node_.assign(n, false);
    torsion_dof_.assign(n, 0);
    for (const fem::Beam& b : f_.beams()) {
      beam_node_[b.n1] = beam_node_[b.n2] = true;
      const double dx = f_.nodes()[b.n2].x - f_.nodes()[b.n1].x;
      const double dy = f_.nodes()[b.n2].y - f_.nodes()[b.n1].y;
      for (int k : {b.n1, b.n2})
        if (torsion_dof_[k] == 0) torsion_dof_[k] = std::abs(dx) >= std::abs(dy) ? 4 : 5;
    }
    rigid_of_.assign(n, -1);
    for (std::size_t r = 0; r < f_.rigid_bodies().size(); ++r)
      for (int s : f_.rigid_bodies()[r].slaves) rigid_of_[s] = static_cast<int>(r);
    next_node_ = n + 1;
    for (const fem::RigidBody& rb : f_.rigid_bodies())
      if (!beam_node_[rb.master] && !rotation_node_.count(rb.master))
        rotation_node_[rb.master] = next_node_++;
    for (const fem::PointMass& p : f_.point_masses()) {
      if (p.J <= 0) continue;
      if (!(rotation_node_.count(p.node) || beam_node_[p.node]) || !(p.m > 0))
        throw std::invalid_argument(
            "calculix_deck: a rotary inertia without a mass, or at a node without a rotation, "
            "cannot be exported");
      // Two halves of m at +-r along x: the same mass, centre and J = m r^2 about the node.
      const double r = std::sqrt(p.J / p.m);
      const fem::Node& c = f_.nodes()[p.node];
      extra_.push_back({c.x + r, c.y, p.node, p.m / 2});
      extra_.push_back({c.x - r, c.y, p.node, p.m / 2});
    }
    first_extra_ = next_node_;
    next_node_ += static_cast<int>(extra_.size());
  }

  // ccx (node, dof) of fem node n's rotation r_z.
  Term rotation(int n) {
    if (beam_node_[n]) {
      knot_.insert(n);
      return {n + 1, 6, 1};
    }
    if (auto it = rotation_node_.find(n); it != rotation_node_.end()) return {it->second, 1, 1};
    if (rigid_of_[n] >= 0) return rotation(f_.rigid_bodies()[rigid_of_[n]].master);
    throw std::invalid_argument("calculix_deck: node " + std::to_string(n) +
                                " has no rotation in the deck");
  }

  Term dof(fem::DofRef r) {
    if (r.dof == fem::Dof::Rz) return rotation(r.node);
    return {r.node + 1, r.dof == fem::Dof::Ux ? 1 : 2, 1};
  }

  int theta_node_of_B() const {
    if (variant_ != mechanism::Variant::Passive) return 0;
    const auto it = rotation_node_.find(mesh_.node_B());
    return it == rotation_node_.end() ? 0 : it->second;
  }

  // A stub for each knot: perpendicular to the node's beam in the plane, as long as the
  // section is high (not tiny: a stub far shorter than its section makes a badly shaped solid).
  void make_stubs() {
    for (int n : knot_) {
      const fem::Beam* beam = nullptr;
      for (const fem::Beam& b : f_.beams())
        if (b.n1 == n || b.n2 == n) {
          beam = &b;
          break;
        }
      const fem::Node& a = f_.nodes()[beam->n1];
      const fem::Node& b = f_.nodes()[beam->n2];
      const double L = std::hypot(b.x - a.x, b.y - a.y);
      const fem::Section& sec = f_.sections()[beam->section];
      const double h = std::sqrt(12 * sec.I / sec.A);
      const double px = -(b.y - a.y) / L, py = (b.x - a.x) / L;
      const fem::Node& c = f_.nodes()[n];
      stubs_.push_back({n, next_node_++, c.x + h * px, c.y + h * py, beam->section,
                        std::abs(px) >= std::abs(py) ? 4 : 5});
    }
  }

  void heading() {
    line("*HEADING");
    line(o_.heading.empty() ? std::string("stiffmap FE model") : o_.heading);
    line("** Written by stiffmap export-ccx (io/calculix.cpp; docs/calculix.md). SI units: m, kg,");
    line("** N, Pa, s. The planar model (x, y) in 3-D: z held at every node, and at every beam");
    line("** node the out-of-plane rotation nearer its axis (torsion).");
  }

  void nodes() {
    line("*NODE, NSET=N_ALL");
    for (int i = 0; i < f_.num_nodes(); ++i) {
      const fem::Node& n = f_.nodes()[i];
      line(std::to_string(i + 1) + ", " + num(n.x) + ", " + num(n.y) + ", 0");
    }
    if (!rotation_node_.empty() || !extra_.empty() || !stubs_.empty()) {
      line("** Rotation nodes (DOF 1 = r_z of a rigid body's master), the point-mass halves, the");
      line("** free ends of the knots' stubs");
      line("*NODE, NSET=N_EXTRA");
      for (const auto& [master, id] : rotation_node_) {
        const fem::Node& n = f_.nodes()[master];
        line(std::to_string(id) + ", " + num(n.x) + ", " + num(n.y) + ", 0");
      }
      int id = first_extra_;
      for (const Extra& e : extra_)
        line(std::to_string(id++) + ", " + num(e.x) + ", " + num(e.y) + ", 0");
      for (const Stub& st : stubs_)
        line(std::to_string(st.end) + ", " + num(st.x) + ", " + num(st.y) + ", 0");
    }
    line("*NSET, NSET=N_B");
    std::string b = std::to_string(mesh_.node_B() + 1);
    if (const int r = theta_node_of_B(); r > 0) b += ", " + std::to_string(r);
    line(b);
  }

  void elements() {
    const auto& beams = f_.beams();
    std::map<int, std::vector<int>> by_member;
    for (std::size_t e = 0; e < beams.size(); ++e)
      by_member[static_cast<int>(mesh_.element_member(static_cast<int>(e)))].push_back(
          static_cast<int>(e));
    for (const auto& [m, list] : by_member) {
      line(std::string("*ELEMENT, TYPE=B31, ELSET=") +
           calculix_member_name(static_cast<mesh::Member>(m)));
      for (int e : list)
        line(std::to_string(e + 1) + ", " + std::to_string(beams[e].n1 + 1) + ", " +
             std::to_string(beams[e].n2 + 1));
    }
    int id = static_cast<int>(beams.size()) + 1;
    for (std::size_t k = 0; k < stubs_.size(); ++k) {
      line("*ELEMENT, TYPE=B31, ELSET=E_STUB" + std::to_string(k));
      line(std::to_string(id++) + ", " + std::to_string(stubs_[k].node + 1) + ", " +
           std::to_string(stubs_[k].end));
    }
    int k = 0;
    for (const fem::PointMass& p : f_.point_masses()) {
      if (p.J > 0) continue;
      line("*ELEMENT, TYPE=MASS, ELSET=E_MASS" + std::to_string(k));
      line(std::to_string(id++) + ", " + std::to_string(p.node + 1));
      line("*MASS, ELSET=E_MASS" + std::to_string(k++));
      line(num(p.m));
    }
    int node = first_extra_;
    for (const Extra& e : extra_) {
      line("*ELEMENT, TYPE=MASS, ELSET=E_MASS" + std::to_string(k));
      line(std::to_string(id++) + ", " + std::to_string(node++));
      line("*MASS, ELSET=E_MASS" + std::to_string(k++));
      line(num(e.m));
    }
  }

  void sections() {
    std::set<int> done;
    for (std::size_t e = 0; e < f_.beams().size(); ++e) {
      const mesh::Member m = mesh_.element_member(static_cast<int>(e));
      if (!done.insert(static_cast<int>(m)).second) continue;
      const fem::Section& sec = f_.sections()[f_.beams()[e].section];
      const std::string name = calculix_member_name(m);
      // A rectangle of the same area and in-plane second moment: h in the plane (local 2),
      // b = A / h out of it (local 1 = z). The expanded solid adds shear and Poisson effects.
      const double h = std::sqrt(12 * sec.I / sec.A);
      const double b = sec.A / h;
      line("*MATERIAL, NAME=M" + name.substr(1));
      line("*ELASTIC");
      line(num(sec.E) + ", " + num(sec.nu));
      line("*DENSITY");
      line(num(sec.rho));
      line("*BEAM SECTION, ELSET=" + name + ", MATERIAL=M" + name.substr(1) + ", SECTION=RECT");
      line(num(b) + ", " + num(h));
      line("0., 0., 1.");
    }
    for (std::size_t k = 0; k < stubs_.size(); ++k) {
      const fem::Section& sec = f_.sections()[stubs_[k].section];
      const double h = std::sqrt(12 * sec.I / sec.A);
      const std::string name = "STUB" + std::to_string(k);
      line("** Knot stub at node " + std::to_string(stubs_[k].node + 1) + ": massless, free end");
      line("*MATERIAL, NAME=M_" + name);
      line("*ELASTIC");
      line(num(sec.E) + ", " + num(sec.nu));
      line("*DENSITY");
      line("0.");
      line("*BEAM SECTION, ELSET=E_" + name + ", MATERIAL=M_" + name + ", SECTION=RECT");
      line(num(sec.A / h) + ", " + num(h));
      line("0., 0., 1.");
    }
  }

  void equation(std::vector<Term> terms) {
    std::vector<Term> t;
    for (const Term& x : terms)
      if (x.c != 0) t.push_back(x);
    line(std::to_string(t.size()));
    std::string l;
    for (std::size_t i = 0; i < t.size(); ++i) {
      l += std::to_string(t[i].node) + ", " + std::to_string(t[i].dof) + ", " + num(t[i].c);
      if (i % 4 == 3 || i + 1 == t.size()) {
        line(l);
        l.clear();
      } else {
        l += ", ";
      }
    }
  }

  void constraints() {
    const bool any = !f_.pins().empty() || !f_.constraints().empty() || !f_.sliders().empty() ||
                     !f_.rigid_bodies().empty() || !extra_.empty();
    if (!any) return;
    line("** Constraints: the first term of each equation is its dependent DOF.");
    line("*EQUATION");
    for (const auto& [master, slave] : f_.pins())
      for (int d : {1, 2}) equation({{slave + 1, d, 1}, {master + 1, d, -1}});
    for (const fem::MultiPointConstraint& c : f_.constraints()) {
      std::vector<Term> t{dof(c.slave)};
      for (std::size_t i = 0; i < c.masters.size(); ++i) {
        Term m = dof(c.masters[i]);
        m.c = -c.coefficients[i];
        t.push_back(m);
      }
      equation(t);
    }
    const auto carried = [&](int master, double x, double y, int node, bool beam) {
      const fem::Node& p = f_.nodes()[master];
      Term th = rotation(master);
      // u_s = u_m - th (y_s - y_m), v_s = v_m + th (x_s - x_m), th_s = th_m
      equation({{node, 1, 1}, {master + 1, 1, -1}, {th.node, th.dof, y - p.y}});
      equation({{node, 2, 1}, {master + 1, 2, -1}, {th.node, th.dof, -(x - p.x)}});
      if (beam) {
        knot_.insert(node - 1);
        equation({{node, 6, 1}, {th.node, th.dof, -1}});
      }
    };
    for (const fem::RigidBody& rb : f_.rigid_bodies())
      for (int s : rb.slaves)
        carried(rb.master, f_.nodes()[s].x, f_.nodes()[s].y, s + 1, beam_node_[s]);
    int node = first_extra_;
    for (const Extra& e : extra_) carried(e.master, e.x, e.y, node++, false);
    for (const fem::Slider& sl : f_.sliders()) {
      // The translation normal to the slide (along t, t . direction = 0) and the rotation
      // shared; the dependent term is the slave's larger component of t (never a zero).
      const double tx = sl.direction.y(), ty = -sl.direction.x();
      const int s = sl.slave + 1, m = sl.master + 1;
      if (std::abs(tx) >= std::abs(ty))
        equation({{s, 1, tx}, {s, 2, ty}, {m, 1, -tx}, {m, 2, -ty}});
      else
        equation({{s, 2, ty}, {s, 1, tx}, {m, 1, -tx}, {m, 2, -ty}});
      if (beam_node_[sl.slave]) {
        knot_.insert(sl.slave);
        const Term th = rotation(sl.master);
        equation({{s, 6, 1}, {th.node, th.dof, -1}});
      }
    }
  }

  void boundaries() {
    line("*BOUNDARY");
    std::set<std::pair<int, int>> fixed;
    for (int d : f_.fixed_dofs()) {
      const int n = d / fem::kDofsPerNode;
      const auto k = static_cast<fem::Dof>(d % fem::kDofsPerNode);
      if (k == fem::Dof::Rz && !beam_node_[n] && !rotation_node_.count(n)) continue;
      // A held rotation of a beam node is an SPC, which ccx applies without a knot.
      const Term t = k == fem::Dof::Rz && beam_node_[n] ? Term{n + 1, 6, 1} : dof({n, k});
      fixed.insert({t.node, t.dof});
    }
    for (const auto& [n, d] : fixed)
      line(std::to_string(n) + ", " + std::to_string(d) + ", " + std::to_string(d));
    line("** Out of plane: z of every node; at a beam node also the rotation about x or y");
    line("** nearer its axis (torsion); a rotation node's DOF 2 and 3");
    for (int i = 0; i < f_.num_nodes(); ++i) {
      line(std::to_string(i + 1) + ", 3, 3");
      if (beam_node_[i]) {
        const std::string d = std::to_string(torsion_dof_[i]);
        line(std::to_string(i + 1) + ", " + d + ", " + d);
      }
    }
    for (const auto& [master, id] : rotation_node_) line(std::to_string(id) + ", 2, 3");
    for (int i = 0; i < static_cast<int>(extra_.size()); ++i)
      line(std::to_string(first_extra_ + i) + ", 3, 3");
    for (const Stub& st : stubs_) {
      line(std::to_string(st.end) + ", 3, 3");
      line(std::to_string(st.end) + ", " + std::to_string(st.torsion) + ", " +
           std::to_string(st.torsion));
    }
  }

  void load_step(const std::string& title, const Eigen::Vector3d& F, bool file) {
    const int B = mesh_.node_B() + 1;
    const int R = theta_node_of_B();
    line("** " + title);
    line("*STEP");
    line("*STATIC");
    line("*CLOAD, OP=NEW");
    line(std::to_string(B) + ", 1, " + num(F.x()));
    line(std::to_string(B) + ", 2, " + num(F.y()));
    if (R > 0)
      line(std::to_string(R) + ", 1, " + num(F.z()));
    else if (variant_ == mechanism::Variant::Passive && beam_node_[mesh_.node_B()])
      line(std::to_string(B) + ", 6, " + num(F.z()));  // a beam node B (a beam cursor or platform)
    line("*NODE PRINT, NSET=N_B");
    line("U");
    if (file) {
      line("*NODE FILE");
      line("U");
    }
    line("*END STEP");
  }

  void steps(CalculixDeck& deck) {
    const bool chain = variant_ == mechanism::Variant::Passive;
    load_step("Step 1: the load at B (F_x N, F_y N, M_z N m on the rotation node)", model_.load,
              true);
    deck.static_steps = 1;
    if (o_.unit_loads) {
      const char* names[] = {"unit F_x at B", "unit F_y at B", "unit M_z at B"};
      for (int k = 0; k < (chain ? 3 : 2); ++k) {
        load_step("Step " + std::to_string(k + 2) + ": " + names[k] + " (compliance column " +
                      std::to_string(k + 1) + ")",
                  Eigen::Vector3d::Unit(k), false);
        ++deck.static_steps;
      }
    }
    line("** Last step: the lowest modes");
    line("*STEP");
    line("*FREQUENCY");
    line(std::to_string(o_.modes));
    line("*NODE PRINT, NSET=N_B");
    line("U");
    line("*NODE FILE");
    line("U");
    line("*END STEP");
  }
};

}  // namespace

const char* calculix_member_name(mesh::Member m) {
  switch (m) {
    case mesh::Member::Link1:
      return "E_LINK1";
    case mesh::Member::Link2:
      return "E_LINK2";
    case mesh::Member::Link3:
      return "E_LINK3";
    case mesh::Member::Link4:
      return "E_LINK4";
    case mesh::Member::Crank7:
      return "E_CRANK7";
    case mesh::Member::Crank8:
      return "E_CRANK8";
    case mesh::Member::Coupler7:
      return "E_COUPLER7";
    case mesh::Member::Coupler8:
      return "E_COUPLER8";
    case mesh::Member::Cursor:
      return "E_CURSOR";
    case mesh::Member::Platform:
      return "E_PLATFORM";
  }
  return "E_OTHER";
}

CalculixDeck calculix_deck(const mesh::Model& model, const mesh::Mesh& mesh,
                           mechanism::Variant variant, const CalculixOptions& options) {
  return Writer(model, mesh, variant, options).write();
}

CalculixExport calculix_deck_at(const compare::Settings& settings, double x_mm, double y_mm,
                                mechanism::Variant variant, const CalculixOptions& options) {
  const mechanism::Model mech(settings.mech);
  mechanism::Data pose;
  CalculixExport out;
  out.reason = mechanism::workspace_check(mech, pose, {x_mm * 1e-3, y_mm * 1e-3, 0});
  if (out.reason != mechanism::Reason::Reachable) return out;
  const mesh::Model fe(settings.mech, settings.fe);
  mesh::Data data;
  mesh::build_mesh(fe, data, pose, variant);
  out.deck = calculix_deck(fe, data.mesh(variant), variant, options);
  return out;
}

}  // namespace stiffmap::io
