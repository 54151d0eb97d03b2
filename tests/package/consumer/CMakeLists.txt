# A project outside stiffmap using its installed CMake package (tests/CMakeLists.txt,
# package_consumer; docs/export.md).
cmake_minimum_required(VERSION 3.20)
project(stiffmap_consumer LANGUAGES CXX)
set(CMAKE_CXX_STANDARD 20)
find_package(stiffmap 0.1 REQUIRED)
add_executable(consumer main.cpp)
target_link_libraries(consumer PRIVATE stiffmap::lumped stiffmap::mesh)
