stiffmap_module(mesh DEPS mechanism fem)
