stiffmap_module(output DEPS Eigen3::Eigen nlohmann_json::nlohmann_json PNG::PNG Freetype::Freetype PkgConfig::OSMESA)
target_compile_definitions(output PRIVATE STIFFMAP_FONT_DIR="/usr/share/fonts/truetype/dejavu")
