stiffmap_module(cluster DEPS jobs MPI::MPI_CXX)
