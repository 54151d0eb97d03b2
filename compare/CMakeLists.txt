stiffmap_module(compare DEPS mechanism lumped mesh)
