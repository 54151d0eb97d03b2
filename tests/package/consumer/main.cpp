// The lumped model and the FE at one pose through the installed libraries: prints f1 of both.
#include <cstdio>

#include "lumped/model.hpp"
#include "mechanism/kinematics.hpp"
#include "mechanism/params.hpp"
#include "mesh/model.hpp"

int main() {
  using namespace stiffmap;
  const mechanism::Params table1 = mechanism::table1();
  const lumped::Model lumped_model(table1);
  lumped::Data lumped_data;
  if (lumped::evaluate(lumped_model, lumped_data, {0.0, 0.55, 0.0}) != mechanism::Reason::Reachable)
    return 1;
  const mesh::Model fe_model(table1);
  mesh::Data fe_data;
  if (!mesh::evaluate(fe_model, fe_data, lumped_data.mech, mechanism::Variant::Passive).ok())
    return 1;
  std::printf("f1 = %.2f Hz (lumped), %.2f Hz (FE) at (0, 550) mm\n",
              lumped_data.passive.frequencies_hz(0),
              fe_data.result(mechanism::Variant::Passive).frequencies_hz[0]);
}
