#pragma once
// The error budget (issue 12): a ladder of models at one pose, each rung differing from the one
// before by one assumption, so that the lumped model's error splits into what each assumption
// costs. Default order:
//   lumped_paper       the lumped model, Eqs. 37-39 as printed
//   lumped_consistent  with the cursor's lever term (the consistent inertia reading)
//   guyan              the exact static condensation of the FE onto B (its stiffness is the
//                      lumped K_x) with the mass condensed from the FE's static deflection
//                      shapes: T = K^-1 E (E^T K^-1 E)^-1, M_G = T^T M T
//   fe                 the FE, rigid cursor and platform, Euler-Bernoulli links
//   fe_cursor          + the cursor as a beam (links.cursor section)
//   fe_platform        + the platform as a beam (links.l5 section)
//   fe_shear           + Timoshenko links
// Frequencies are reported in lumped-mode order: each rung's modes are paired with the rung
// before's (score: MAC on B's motion, weighted by the consistent lumped M_x, times the modal
// mass, as compare/pairing), so a mode is followed up the ladder; NaN where none is paired.
#include <Eigen/Core>
#include <array>
#include <memory>
#include <string>
#include <vector>

#include "compare/settings.hpp"
#include "mechanism/reason.hpp"
#include "mechanism/variant.hpp"

namespace stiffmap::compare {

enum class Rung { LumpedPaper, LumpedConsistent, Guyan, Fe, FeCursor, FePlatform, FeShear };
inline constexpr int kRungCount = 7;
const char* rung_key(Rung r);  // the stable identifiers above
// Parses a key; false when it is none of them.
bool rung_of(const std::string& key, Rung& out);
std::vector<Rung> default_ladder();
// Settings::budget_steps (budget.steps) as rungs; the default ladder when empty. Throws
// std::invalid_argument for an unknown key.
std::vector<Rung> ladder_of(const Settings& settings);

struct RungResult {
  bool computed = false;
  std::string error;      // why not, at a reachable pose
  bool certified = true;  // FE rungs: the Sturm count and residuals passed
  Eigen::Vector3d deflection = Eigen::Vector3d::Zero();  // m, m, rad
  Eigen::Matrix3d compliance = Eigen::Matrix3d::Zero();  // top-left 2x2 without the chain
  // One per lumped mode (3 with the chain, 2 without), ascending in the first rung's order.
  std::vector<double> frequencies_hz;
  Eigen::MatrixXd platform_modes;          // 3 x lumped modes: B's motion of the paired mode
  std::vector<double> all_frequencies_hz;  // the rung's own modes, ascending, unpaired
  // The mass at B of the lumped rungs (M_x) and of guyan (M_G); zero for the FE rungs.
  Eigen::Matrix3d mass = Eigen::Matrix3d::Zero();
};

struct BudgetRecord {
  double x_mm = 0, y_mm = 0;
  mechanism::Reason reason = mechanism::Reason::Reachable;
  std::vector<Rung> ladder;
  std::vector<std::array<RungResult, 2>> rungs;  // [rung in ladder order][variant]
};

// The quantities a step's change is reported for: f1, f2[, f3], dy[, ctt] ("ctt" is C_thetatheta).
std::vector<std::string> budget_quantities(mechanism::Variant v);
// Quantity q of a rung's result (Hz, m, rad/(N m)); NaN where the rung has none.
double budget_quantity(const RungResult& r, const std::string& q);
// Step k's change of q: (rung k - rung k-1) / |rung k-1|; NaN where either is missing.
double budget_delta(const BudgetRecord& b, std::size_t k, mechanism::Variant v,
                    const std::string& q);

// Per thread, like Evaluator: the models of every rung and their preallocated data.
class BudgetEvaluator {
 public:
  BudgetEvaluator(const Settings& settings, std::vector<Rung> ladder = default_ladder());
  ~BudgetEvaluator();
  BudgetEvaluator(BudgetEvaluator&&) noexcept;
  BudgetEvaluator& operator=(BudgetEvaluator&&) noexcept;

  // warm: the eigen solves start from the previous pose's modes (the pose before on a grid
  // line); false gives results that depend on this pose alone.
  BudgetRecord record(double x_mm, double y_mm, bool warm = false);

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace stiffmap::compare
