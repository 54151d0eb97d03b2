stiffmap_module(lumped DEPS mechanism)
