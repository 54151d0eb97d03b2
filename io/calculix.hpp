#pragma once
// The CalculiX (ccx 2.20) input deck of one pose's FE model, exactly as mesh/ builds it: the
// nodes and beams of mesh::Mesh's fem::Model, its sections, supports, pins, slider, rigid
// bodies and point masses, the load at B. Pure text building: nothing is solved here, and no
// physics is decided here that mesh/ has not decided. The deck is the planar problem posed in
// 3-D (out-of-plane motion held); docs/calculix.md says how each CalculiX quirk is handled.
#include <string>

#include "compare/settings.hpp"
#include "mechanism/reason.hpp"
#include "mechanism/variant.hpp"
#include "mesh/model.hpp"

namespace stiffmap::io {

struct CalculixOptions {
  int modes = 6;           // eigenpairs asked of the *FREQUENCY step (>= 1)
  bool unit_loads = true;  // one static step per unit load at B (F_x, F_y[, M_z]) after the load
  std::string heading;     // free text for *HEADING (one line; the pose, the configuration)
};

// What a reader of ccx's output needs to find B's results.
struct CalculixDeck {
  std::string text;
  int node_B = 0;  // ccx node of B (translations: DOF 1, 2)
  // ccx node whose DOF 1 is B's rotation r_z; 0 without the chain, and where B is a beam node
  // (fe.cursor or fe.platform = "beam": r_z is B's own DOF 6, loaded there, not printed)
  int node_rotation = 0;
  int static_steps = 0;  // the load, then the unit loads; then one *FREQUENCY step
  int modes = 0;
};

// The deck of `mesh` (built by mesh::build_mesh or mesh::evaluate for `variant` at a pose).
// Throws std::invalid_argument naming the fe. key when the model uses what the deck cannot
// express (lumped mass, a torsional actuator spring, a rotary inertia away from a rigid body).
CalculixDeck calculix_deck(const mesh::Model& model, const mesh::Mesh& mesh,
                           mechanism::Variant variant, const CalculixOptions& options = {});

// The deck of the pose (x_mm, y_mm) (platform horizontal), its FE model built from `settings`
// as compare::Evaluator builds it (mesh::Model(settings.mech, settings.fe), mesh::build_mesh).
// `reason` is not Reachable (and `deck` empty) outside the workspace.
struct CalculixExport {
  mechanism::Reason reason = mechanism::Reason::Reachable;
  CalculixDeck deck;
};
CalculixExport calculix_deck_at(const compare::Settings& settings, double x_mm, double y_mm,
                                mechanism::Variant variant, const CalculixOptions& options = {});

// Name of a member's element set in the deck (E_LINK1, E_COUPLER7, ...).
const char* calculix_member_name(mesh::Member m);

}  // namespace stiffmap::io
