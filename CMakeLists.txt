cmake_minimum_required(VERSION 3.20)
project(stiffmap VERSION 0.1.0 LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()
list(APPEND CMAKE_MODULE_PATH ${CMAKE_CURRENT_SOURCE_DIR}/cmake)

option(STIFFMAP_BUILD_TESTS "Build the GoogleTest suite" ON)
option(STIFFMAP_BUILD_BENCH "Build the Google Benchmark programs" ON)
option(STIFFMAP_FUZZ "Build the libFuzzer harnesses of tests/fuzz (clang; see scripts/fuzz)" OFF)
option(STIFFMAP_MPI "Split map and study over MPI ranks (cluster/) when CMake finds MPI" ON)
option(STIFFMAP_PYTHON "Build the Python module (python/) when Python's development files and pybind11 are found" ON)

find_package(Eigen3 3.4 REQUIRED CONFIG)
find_package(Spectra 1.0 REQUIRED CONFIG)
find_package(CHOLMOD REQUIRED)
find_package(tomlplusplus REQUIRED CONFIG)
find_package(CLI11 REQUIRED CONFIG)
find_package(nlohmann_json 3 REQUIRED CONFIG)
find_package(PNG REQUIRED)
find_package(Freetype REQUIRED)
find_package(OpenMP REQUIRED COMPONENTS CXX)
find_package(PkgConfig REQUIRED)
pkg_check_modules(OSMESA REQUIRED IMPORTED_TARGET osmesa)

# The Python module (python/, docs/python.md): only when Python's development files and pybind11
# are both found; without them everything else builds and tests as before. Debian's python3
# first (its python3-numpy and python3-pytest run the tests), as tests/CMakeLists.txt does.
set(STIFFMAP_WITH_PYTHON OFF)
if(STIFFMAP_PYTHON AND NOT STIFFMAP_FUZZ)
  if(NOT DEFINED Python_EXECUTABLE AND EXISTS /usr/bin/python3)
    set(Python_EXECUTABLE /usr/bin/python3)
  endif()
  find_package(Python 3 QUIET COMPONENTS Interpreter Development.Module)
  if(Python_FOUND)
    set(PYBIND11_FINDPYTHON ON)
    find_package(pybind11 CONFIG QUIET)
  endif()
  if(Python_FOUND AND pybind11_FOUND)
    set(STIFFMAP_WITH_PYTHON ON)
    # The static libraries are linked into the module, a shared object.
    set(CMAKE_POSITION_INDEPENDENT_CODE ON)
    message(STATUS "stiffmap: Python module on (Python ${Python_VERSION}, pybind11 ${pybind11_VERSION})")
  else()
    message(STATUS "stiffmap: Python module off (needs python3-dev and pybind11-dev; scripts/install-deps)")
  endif()
endif()

# MPI (cluster/, docs/cluster.md): only when found; without it everything else builds and tests
# as before, and a run started by mpirun with several ranks is refused.
set(STIFFMAP_WITH_MPI OFF)
if(STIFFMAP_MPI AND NOT STIFFMAP_FUZZ)
  find_package(MPI QUIET COMPONENTS CXX)
  if(MPI_CXX_FOUND)
    set(STIFFMAP_WITH_MPI ON)
    message(STATUS "stiffmap: MPI on (${MPIEXEC_EXECUTABLE})")
  else()
    message(STATUS "stiffmap: MPI off (needs libopenmpi-dev; scripts/install-deps)")
  endif()
endif()

# errno is never read: without it GCC pairs sin and cos of one angle into one sincos call, keeps
# repeated calls once, and inlines sqrt (same results, docs/lumped.md "Speed").
add_compile_options($<$<COMPILE_LANGUAGE:CXX>:-fno-math-errno>)

add_library(stiffmap_warnings INTERFACE)
target_compile_options(stiffmap_warnings INTERFACE -Wall -Wextra -Wpedantic)

include(GNUInstallDirs)
include(CMakePackageConfigHelpers)

# stiffmap_module(NAME DEPS ...): one static library from the .cpp files of its folder, also
# stiffmap::NAME; installed with its headers in include/NAME/ and exported in the CMake package
# (docs/export.md).
function(stiffmap_module name)
  cmake_parse_arguments(ARG "" "" "DEPS" ${ARGN})
  file(GLOB sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
  file(GLOB headers CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.hpp)
  set(includes $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}> $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
  if(NOT sources)
    # A module with headers only so far.
    add_library(${name} INTERFACE)
    target_include_directories(${name} INTERFACE ${includes})
    target_link_libraries(${name} INTERFACE ${ARG_DEPS})
  else()
    add_library(${name} STATIC ${sources})
    target_include_directories(${name} PUBLIC ${includes})
    target_link_libraries(${name} PUBLIC ${ARG_DEPS} PRIVATE $<BUILD_INTERFACE:stiffmap_warnings>)
  endif()
  add_library(stiffmap::${name} ALIAS ${name})
  set_target_properties(${name} PROPERTIES EXPORT_NAME ${name})
  install(TARGETS ${name} EXPORT stiffmapTargets ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR})
  install(FILES ${headers} DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/${name})
endfunction()

if(STIFFMAP_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
    message(FATAL_ERROR "STIFFMAP_FUZZ needs clang (libFuzzer): CXX=clang++ CC=clang cmake ...")
  endif()
  add_link_options(-fsanitize=address,undefined)
endif()

add_subdirectory(fem)
add_subdirectory(mechanism)
add_subdirectory(lumped)
add_subdirectory(mesh)
add_subdirectory(output)
add_subdirectory(compare)
add_subdirectory(io)
add_subdirectory(plots)
add_subdirectory(jobs)
if(STIFFMAP_WITH_MPI)
  add_subdirectory(cluster)
endif()
add_subdirectory(app)

# The CMake package: find_package(stiffmap) gives stiffmap::fem, stiffmap::lumped, ... with their
# dependencies found again by stiffmapConfig.cmake (CHOLMOD through cmake/FindCHOLMOD.cmake).
set(STIFFMAP_CMAKE_DIR ${CMAKE_INSTALL_LIBDIR}/cmake/stiffmap)
install(EXPORT stiffmapTargets NAMESPACE stiffmap:: DESTINATION ${STIFFMAP_CMAKE_DIR})
configure_package_config_file(cmake/stiffmapConfig.cmake.in
  ${PROJECT_BINARY_DIR}/stiffmapConfig.cmake INSTALL_DESTINATION ${STIFFMAP_CMAKE_DIR})
# 0.x: a minor version may change the API.
write_basic_package_version_file(${PROJECT_BINARY_DIR}/stiffmapConfigVersion.cmake
  COMPATIBILITY SameMinorVersion)
install(FILES ${PROJECT_BINARY_DIR}/stiffmapConfig.cmake
              ${PROJECT_BINARY_DIR}/stiffmapConfigVersion.cmake cmake/FindCHOLMOD.cmake
        DESTINATION ${STIFFMAP_CMAKE_DIR})

if(STIFFMAP_BUILD_TESTS)
  find_package(GTest REQUIRED CONFIG)
  enable_testing()
  include(GoogleTest)
  add_subdirectory(tests)
endif()
# After enable_testing(): python/ adds its pytest run to ctest.
if(STIFFMAP_WITH_PYTHON)
  add_subdirectory(python)
endif()
if(STIFFMAP_FUZZ)
  # Coverage for libFuzzer and ASan + UBSan checks in the code the harnesses run: the
  # configuration, the geometry it is checked against, map.csv's columns and the errors they
  # recompute. The solvers they never call stay uninstrumented: instrumented, Eigen and Spectra
  # take many minutes to compile.
  set(STIFFMAP_FUZZ_FLAGS -O1 -g -fno-omit-frame-pointer
      -fsanitize=fuzzer-no-link,address,undefined -fno-sanitize-recover=undefined)
  target_compile_options(mechanism PRIVATE ${STIFFMAP_FUZZ_FLAGS})
  target_compile_options(io PRIVATE ${STIFFMAP_FUZZ_FLAGS})
  set_source_files_properties(compare/errors.cpp compare/grid.cpp compare/map_result.cpp
                              compare/stats.cpp TARGET_DIRECTORY compare
                              PROPERTIES COMPILE_OPTIONS "${STIFFMAP_FUZZ_FLAGS}")
  add_subdirectory(tests/fuzz)
endif()
if(STIFFMAP_BUILD_BENCH)
  find_package(benchmark REQUIRED CONFIG)
  add_subdirectory(bench)
endif()
