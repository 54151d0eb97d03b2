stiffmap_module(compare DEPS mechanism lumped mesh output tomlplusplus::tomlplusplus nlohmann_json::nlohmann_json OpenMP::OpenMP_CXX)
