#pragma once

namespace stiffmap::mesh {

enum class ElementType { EulerBernoulli, Timoshenko };
enum class MassType { Consistent, Lumped };
enum class MemberModel { Rigid, Beam };

struct Options {
  int elements_per_link = 8;
  double element_length = 0;  // m; > 0 overrides elements_per_link (ceil(length / this))
  ElementType element = ElementType::EulerBernoulli;
  MassType mass = MassType::Consistent;
  MemberModel cursor = MemberModel::Rigid;
  MemberModel platform = MemberModel::Rigid;
  int modes = 6;
};

}  // namespace stiffmap::mesh
