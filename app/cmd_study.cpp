#include <iostream>

#include "app/commands.hpp"

namespace stiffmap::app {

int run_study(const compare::Config&, const compare::Settings&, const StudyArgs&) {
  std::cerr << "stiffmap study: not built yet; nothing was computed or written.\n";
  return kExitFailure;
}

}  // namespace stiffmap::app
