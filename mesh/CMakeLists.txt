stiffmap_module(mesh DEPS mechanism lumped fem)
