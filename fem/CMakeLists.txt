stiffmap_module(fem DEPS Eigen3::Eigen Spectra::Spectra CHOLMOD::CHOLMOD)
# The batched kernels run compiled for AVX-512, AVX2 or x86-64 (chosen at run time) and must give
# the same bits on each: no a * b + c fused into one rounding where the ISA has FMA.
set_source_files_properties(batch_ldlt.cpp batch_eigen.cpp PROPERTIES COMPILE_OPTIONS -ffp-contract=off)
