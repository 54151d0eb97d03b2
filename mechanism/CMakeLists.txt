stiffmap_module(mechanism DEPS Eigen3::Eigen)
