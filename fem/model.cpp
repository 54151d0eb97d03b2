#include "fem/model.hpp"

#include <string>

#include "fem/status.hpp"

namespace stiffmap::fem {

void Model::check_node(int node) const {
  if (node < 0 || node >= num_nodes())
    throw ModelError("node index " + std::to_string(node) + " out of range");
}

// Fingerprint of the topology: two models built by the same sequence of additions share it.
void Model::mix(std::initializer_list<std::int64_t> values) {
  for (std::int64_t v : values) {
    std::uint64_t z = version_ ^ (static_cast<std::uint64_t>(v) + 0x9e3779b97f4a7c15ULL);
    z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
    z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
    version_ = z ^ (z >> 31);
  }
}

int Model::dof(int node, Dof d) const {
  check_node(node);
  return kDofsPerNode * node + static_cast<int>(d);
}

int Model::add_node(double x, double y) {
  nodes_.push_back({x, y});
  mix({1});
  return num_nodes() - 1;
}

int Model::add_section(const Section& s) {
  sections_.push_back(s);
  return static_cast<int>(sections_.size()) - 1;
}

int Model::add_beam(int n1, int n2, int section, BeamTheory theory) {
  check_node(n1);
  check_node(n2);
  if (n1 == n2) throw ModelError("beam connects node " + std::to_string(n1) + " to itself");
  if (section < 0 || section >= static_cast<int>(sections_.size()))
    throw ModelError("section index " + std::to_string(section) + " out of range");
  beams_.push_back({n1, n2, section, theory});
  mix({2, n1, n2, section, static_cast<int>(theory)});
  return static_cast<int>(beams_.size()) - 1;
}

int Model::add_point_mass(int node, double m, double J) {
  check_node(node);
  point_masses_.push_back({node, m, J});
  mix({3, node});
  return static_cast<int>(point_masses_.size()) - 1;
}

int Model::add_ground_spring(int node, double kx, double ky, double kr) {
  check_node(node);
  springs_.push_back({node, kx, ky, kr});
  mix({4, node});
  return static_cast<int>(springs_.size()) - 1;
}

void Model::fix(int node, Dof d) {
  fixed_.push_back(dof(node, d));
  mix({5, fixed_.back()});
}

void Model::fix_node(int node) {
  fix(node, Dof::Ux);
  fix(node, Dof::Uy);
  fix(node, Dof::Rz);
}

void Model::fix_translations(int node) {
  fix(node, Dof::Ux);
  fix(node, Dof::Uy);
}

int Model::add_constraint(DofRef slave, std::vector<DofRef> masters,
                          std::vector<double> coefficients) {
  check_node(slave.node);
  if (masters.size() != coefficients.size())
    throw ModelError("constraint: as many coefficients as masters are needed");
  for (const DofRef& m : masters) check_node(m.node);
  mix({6, dof(slave)});
  for (const DofRef& m : masters) mix({dof(m)});
  mpcs_.push_back({slave, std::move(masters), std::move(coefficients)});
  return static_cast<int>(mpcs_.size()) - 1;
}

void Model::add_pin(int master, int slave) {
  check_node(master);
  check_node(slave);
  pins_.emplace_back(master, slave);
  mix({7, master, slave});
}

int Model::add_slider(int master, int slave, const Eigen::Vector2d& direction) {
  check_node(master);
  check_node(slave);
  sliders_.push_back({master, slave, {1.0, 0.0}});
  mix({8, master, slave});
  const int id = static_cast<int>(sliders_.size()) - 1;
  set_slider_direction(id, direction);
  return id;
}

int Model::add_rigid_body(int master, std::vector<int> slaves) {
  check_node(master);
  for (int s : slaves) check_node(s);
  mix({9, master});
  for (int s : slaves) mix({s});
  rigid_bodies_.push_back({master, std::move(slaves)});
  return static_cast<int>(rigid_bodies_.size()) - 1;
}

void Model::set_node_position(int node, double x, double y) {
  check_node(node);
  nodes_[node] = {x, y};
}

void Model::set_section(int id, const Section& s) { sections_.at(id) = s; }

void Model::set_point_mass(int id, double m, double J) {
  point_masses_.at(id).m = m;
  point_masses_.at(id).J = J;
}

void Model::set_ground_spring(int id, double kx, double ky, double kr) {
  GroundSpring& g = springs_.at(id);
  g.kx = kx;
  g.ky = ky;
  g.kr = kr;
}

void Model::set_constraint_coefficients(int id, const std::vector<double>& coefficients) {
  MultiPointConstraint& c = mpcs_.at(id);
  if (coefficients.size() != c.coefficients.size())
    throw ModelError("constraint: coefficient count is part of the topology");
  c.coefficients = coefficients;
}

void Model::set_slider_direction(int id, const Eigen::Vector2d& direction) {
  const double n = direction.norm();
  if (!(n > 0.0)) throw ModelError("slider direction must be non-zero");
  sliders_.at(id).direction = direction / n;
}

}  // namespace stiffmap::fem
