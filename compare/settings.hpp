#pragma once
#include "lumped/options.hpp"
#include "mechanism/params.hpp"
#include "mesh/options.hpp"

namespace stiffmap::compare {

// Everything a computation needs, in SI (io::settings() builds it from a configuration).
struct Settings {
  mechanism::Params mech;
  lumped::Options lumped;
  mesh::Options fe;
};

}  // namespace stiffmap::compare
