#include "fem/dof_map.hpp"

#include <algorithm>
#include <functional>
#include <string>

#include "fem/status.hpp"

namespace stiffmap::fem {

namespace {

const char* dof_label(int local) {
  static const char* names[3] = {"u_x", "u_y", "r_z"};
  return names[local];
}

}  // namespace

std::string DofMap::full_name(int full_dof) {
  return "node " + std::to_string(full_dof / kDofsPerNode) + " " +
         dof_label(full_dof % kDofsPerNode);
}

std::string DofMap::reduced_name(int reduced) const {
  const int e = ext_of_red_.at(reduced);
  if (e < n_full_) return full_name(e);
  return "slide of slider " + std::to_string(e - n_full_);
}

DofMap::DofMap(const Model& model) {
  n_full_ = model.num_dofs();
  version_ = model.topology_version();
  const int n_ext = n_full_ + static_cast<int>(model.sliders().size());
  kind_.assign(n_ext, Kind::Free);
  std::vector<std::vector<std::pair<int, int>>> terms(n_ext);  // (master ext, slot)
  int slots = 0;
  auto name = [&](int e) {
    return e < n_full_ ? full_name(e) : "slide of slider " + std::to_string(e - n_full_);
  };
  auto add_slave = [&](int s, std::vector<int> masters) {
    if (kind_[s] == Kind::Slave) throw ModelError(name(s) + " is the slave of two constraints");
    if (kind_[s] == Kind::Fixed)
      throw ModelError(name(s) + " is both fixed and a slave; fix its master instead");
    kind_[s] = Kind::Slave;
    for (int m : masters) terms[s].emplace_back(m, slots++);
  };
  for (int f : model.fixed_dofs()) {
    if (kind_[f] == Kind::Slave)
      throw ModelError(name(f) + " is both fixed and a slave; fix its master instead");
    kind_[f] = Kind::Fixed;
  }
  for (const auto& c : model.constraints()) {
    mpc_slot_.push_back(slots);
    std::vector<int> m;
    for (const DofRef& r : c.masters) m.push_back(model.dof(r));
    add_slave(model.dof(c.slave), m);
  }
  for (const auto& [master, slave] : model.pins()) {
    pin_slot_.push_back(slots);
    add_slave(model.dof(slave, Dof::Ux), {model.dof(master, Dof::Ux)});
    add_slave(model.dof(slave, Dof::Uy), {model.dof(master, Dof::Uy)});
  }
  for (std::size_t k = 0; k < model.sliders().size(); ++k) {
    const Slider& s = model.sliders()[k];
    const int aux = n_full_ + static_cast<int>(k);
    slider_slot_.push_back(slots);
    add_slave(model.dof(s.slave, Dof::Ux), {model.dof(s.master, Dof::Ux), aux});
    add_slave(model.dof(s.slave, Dof::Uy), {model.dof(s.master, Dof::Uy), aux});
    add_slave(model.dof(s.slave, Dof::Rz), {model.dof(s.master, Dof::Rz)});
  }
  for (const RigidBody& b : model.rigid_bodies()) {
    rigid_slot_.push_back(slots);
    const int mr = model.dof(b.master, Dof::Rz);
    for (int s : b.slaves) {
      if (s == b.master) throw ModelError("rigid body: master node listed as its own slave");
      add_slave(model.dof(s, Dof::Ux), {model.dof(b.master, Dof::Ux), mr});
      add_slave(model.dof(s, Dof::Uy), {model.dof(b.master, Dof::Uy), mr});
      add_slave(model.dof(s, Dof::Rz), {mr});
    }
  }
  coef_.assign(slots, 0.0);

  reduced_.assign(n_ext, -1);
  for (int e = 0; e < n_ext; ++e) {
    if (kind_[e] != Kind::Free) continue;
    reduced_[e] = n_reduced_++;
    ext_of_red_.push_back(e);
  }

  // Dependency order of the slaves (depth first), rejecting cycles.
  std::vector<std::uint8_t> state(n_ext, 0);  // 0 new, 1 on stack, 2 done
  std::function<void(int)> visit = [&](int e) {
    if (state[e] == 2 || kind_[e] != Kind::Slave) return;
    if (state[e] == 1) throw ModelError("circular constraint through " + name(e));
    state[e] = 1;
    for (const auto& t : terms[e]) visit(t.first);
    state[e] = 2;
    slave_rows_.push_back(e);
  };
  for (int e = 0; e < n_ext; ++e) visit(e);

  // Row patterns: free rows are unit rows, fixed rows empty, slave rows the union of masters'.
  std::vector<std::vector<int>> cols(n_ext);
  for (int e = 0; e < n_ext; ++e)
    if (kind_[e] == Kind::Free) cols[e] = {reduced_[e]};
  for (int s : slave_rows_) {
    std::vector<int> c;
    for (const auto& t : terms[s]) c.insert(c.end(), cols[t.first].begin(), cols[t.first].end());
    std::sort(c.begin(), c.end());
    c.erase(std::unique(c.begin(), c.end()), c.end());
    cols[s] = std::move(c);
  }
  row_ptr_.assign(n_ext + 1, 0);
  for (int e = 0; e < n_ext; ++e) row_ptr_[e + 1] = row_ptr_[e] + static_cast<int>(cols[e].size());
  vals_.assign(row_ptr_[n_ext], 0.0);
  for (int e = 0; e < n_ext; ++e)
    if (kind_[e] == Kind::Free) vals_[row_ptr_[e]] = 1.0;
  auto position = [&](int e, int col) {
    const auto it = std::lower_bound(cols[e].begin(), cols[e].end(), col);
    return row_ptr_[e] + static_cast<int>(it - cols[e].begin());
  };
  for (int s : slave_rows_)
    for (const auto& [m, slot] : terms[s])
      for (int p = row_ptr_[m]; p < row_ptr_[m + 1]; ++p)
        ops_.push_back({position(s, cols[m][p - row_ptr_[m]]), p, slot});

  Tt0_.resize(n_reduced_, n_full_);
  Tt0_.resizeNonZeros(row_ptr_[n_full_]);
  std::copy(row_ptr_.begin(), row_ptr_.begin() + n_full_ + 1, Tt0_.outerIndexPtr());
  for (int e = 0; e < n_full_; ++e)
    std::copy(cols[e].begin(), cols[e].end(), Tt0_.innerIndexPtr() + row_ptr_[e]);
  update(model, Tt0_);
}

void DofMap::fill_coefficients(const Model& model) const {
  for (std::size_t k = 0; k < model.constraints().size(); ++k) {
    const auto& c = model.constraints()[k].coefficients;
    std::copy(c.begin(), c.end(), coef_.begin() + mpc_slot_[k]);
  }
  for (int s : pin_slot_) coef_[s] = coef_[s + 1] = 1.0;
  for (std::size_t k = 0; k < model.sliders().size(); ++k) {
    const Eigen::Vector2d& d = model.sliders()[k].direction;
    double* c = coef_.data() + slider_slot_[k];
    c[0] = 1.0;
    c[1] = d.x();
    c[2] = 1.0;
    c[3] = d.y();
    c[4] = 1.0;
  }
  for (std::size_t k = 0; k < model.rigid_bodies().size(); ++k) {
    const RigidBody& b = model.rigid_bodies()[k];
    const Node& m = model.nodes()[b.master];
    double* c = coef_.data() + rigid_slot_[k];
    for (int s : b.slaves) {
      const Node& p = model.nodes()[s];
      c[0] = 1.0;
      c[1] = -(p.y - m.y);
      c[2] = 1.0;
      c[3] = p.x - m.x;
      c[4] = 1.0;
      c += 5;
    }
  }
}

void DofMap::update(const Model& model, SparseMatrix& Tt) const {
  if (model.topology_version() != version_)
    throw ModelError("DofMap used with a model of a different topology");
  fill_coefficients(model);
  for (int s : slave_rows_)
    std::fill(vals_.begin() + row_ptr_[s], vals_.begin() + row_ptr_[s + 1], 0.0);
  for (const Op& op : ops_) vals_[op.dst] += coef_[op.slot] * vals_[op.src];
  std::copy(vals_.begin(), vals_.begin() + row_ptr_[n_full_], Tt.valuePtr());
}

}  // namespace stiffmap::fem
