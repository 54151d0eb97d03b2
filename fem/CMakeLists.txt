stiffmap_module(fem DEPS Eigen3::Eigen Spectra::Spectra CHOLMOD::CHOLMOD)
