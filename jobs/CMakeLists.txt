stiffmap_module(jobs DEPS compare io plots nlohmann_json::nlohmann_json OpenMP::OpenMP_CXX)
