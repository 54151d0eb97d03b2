#pragma once
#include "compare/config.hpp"

namespace stiffmap::app {

// Exit statuses shared by every command.
inline constexpr int kExitOk = 0;
inline constexpr int kExitFailure = 1;
inline constexpr int kExitBadInput = 2;
inline constexpr int kExitUnreachable = 3;

struct PointArgs {
  double x_mm = 0;
  double y_mm = 0;
  bool json = false;
};

// `stiffmap point X_MM Y_MM`: the pose, its joints and the results of both models.
int run_point(const compare::Config& config, const compare::Settings& settings,
              const PointArgs& args);

}  // namespace stiffmap::app
