#pragma once

namespace stiffmap::mesh {

// The FE cost of one variant at one pose, per stage, s.
struct Seconds {
  double mesh = 0;      // node layout (and, on a topology change, the fem::Model)
  double assemble = 0;  // K, M, T and the reduced K_r, M_r (System construction or update)
  double factor = 0;    // Cholesky of K_r (symbolic analysis only on a topology change)
  double statics = 0;   // the unit load cases
  double eigen = 0;     // the lowest modes (its own shift-invert factorization included)
  double total() const { return mesh + assemble + factor + statics + eigen; }
};

}  // namespace stiffmap::mesh
