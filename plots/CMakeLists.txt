stiffmap_module(plots DEPS compare output nlohmann_json::nlohmann_json)
