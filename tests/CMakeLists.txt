# One GoogleTest executable per module, from the .cpp files of tests/<module>/.
foreach(module fem mechanism lumped mesh output compare io plots jobs app)
  file(GLOB sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${module}/*.cpp)
  if(sources)
    add_executable(test_${module} ${sources})
    set(lib ${module})
    if(module STREQUAL "app")
      set(lib jobs)
    elseif(module STREQUAL "mesh")
      set(lib mesh lumped)  # the tests check the FE against the lumped model; mesh/ does not
    endif()
    target_link_libraries(test_${module} PRIVATE ${lib} GTest::gtest_main stiffmap_warnings)
    target_compile_definitions(test_${module} PRIVATE
      STIFFMAP_BINARY="$<TARGET_FILE:stiffmap>" STIFFMAP_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
    if(module STREQUAL "app" OR module STREQUAL "jobs")
      add_dependencies(test_${module} stiffmap)  # these tests run the executable too
    endif()
    gtest_discover_tests(test_${module} DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 300)
  endif()
endforeach()

# MPI runs through mpirun (docs/cluster.md): only in a build with MPI.
if(STIFFMAP_WITH_MPI)
  add_executable(test_cluster ${CMAKE_CURRENT_SOURCE_DIR}/cluster/test_mpi_ranks.cpp)
  target_link_libraries(test_cluster PRIVATE cluster GTest::gtest_main stiffmap_warnings)
  target_compile_definitions(test_cluster PRIVATE STIFFMAP_BINARY="$<TARGET_FILE:stiffmap>"
                             STIFFMAP_MPIEXEC="${MPIEXEC_EXECUTABLE}")
  add_dependencies(test_cluster stiffmap)
  gtest_discover_tests(test_cluster DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 300)
endif()

# ParaView files read back with Python's xml module (docs/export.md). Debian's python3 first.
find_program(STIFFMAP_PYTHON3 python3 PATHS /usr/bin NO_DEFAULT_PATH)
find_program(STIFFMAP_PYTHON3 python3)
if(STIFFMAP_PYTHON3)
  add_test(NAME vtu_readback
           COMMAND ${STIFFMAP_PYTHON3} ${CMAKE_CURRENT_SOURCE_DIR}/app/vtu_readback.py
                   $<TARGET_FILE:stiffmap> ${CMAKE_CURRENT_BINARY_DIR}/vtu_readback)
else()
  add_test(NAME vtu_readback
           COMMAND sh -c "echo 'vtu_readback SKIPPED: python3 not found (scripts/install-deps installs it)'; exit 77")
endif()
set_tests_properties(vtu_readback PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 300)

# The CMake package: install this build into the build folder, then configure, build and run a
# project outside the tree against it (tests/package/consumer). The compiler and the flags are
# this build's (the sanitizer build links its instrumented libraries).
set(package_dir ${CMAKE_BINARY_DIR}/package-test)
add_test(NAME package_install
         COMMAND ${CMAKE_COMMAND} --install ${CMAKE_BINARY_DIR} --prefix ${package_dir}/prefix)
add_test(NAME package_consumer
         COMMAND ${CMAKE_CTEST_COMMAND} --build-and-test ${CMAKE_CURRENT_SOURCE_DIR}/package/consumer
                 ${package_dir}/consumer --build-generator ${CMAKE_GENERATOR} --build-noclean
                 --build-options -DCMAKE_PREFIX_PATH=${package_dir}/prefix
                 -DCMAKE_BUILD_TYPE=${CMAKE_BUILD_TYPE} -DCMAKE_CXX_COMPILER=${CMAKE_CXX_COMPILER}
                 "-DCMAKE_CXX_FLAGS=${CMAKE_CXX_FLAGS}"
                 "-DCMAKE_EXE_LINKER_FLAGS=${CMAKE_EXE_LINKER_FLAGS}"
                 --test-command consumer)
set_tests_properties(package_install PROPERTIES FIXTURES_SETUP stiffmap_package)
set_tests_properties(package_consumer PROPERTIES FIXTURES_REQUIRED stiffmap_package TIMEOUT 300
                     PASS_REGULAR_EXPRESSION "f1 = 35\\.18 Hz \\(lumped\\), 35\\.28 Hz \\(FE\\)")
