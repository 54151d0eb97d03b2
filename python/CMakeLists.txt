# The Python module `stiffmap` (docs/python.md): bindings over io::Config, compare::Evaluator,
# io::point_json and io::MapTable; no physics here.
# NO_EXTRAS: no LTO (the static libraries are not LTO objects), no stripping.
pybind11_add_module(stiffmap_python MODULE NO_EXTRAS stiffmap_module.cpp)
set_target_properties(stiffmap_python PROPERTIES OUTPUT_NAME _stiffmap
                      LIBRARY_OUTPUT_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR}/stiffmap)
target_link_libraries(stiffmap_python PRIVATE jobs io compare stiffmap_warnings)
# The package: stiffmap/__init__.py next to the native _stiffmap in the build tree.
configure_file(stiffmap/__init__.py ${CMAKE_CURRENT_BINARY_DIR}/stiffmap/__init__.py COPYONLY)

if(STIFFMAP_BUILD_TESTS)
  add_test(NAME python_module
           COMMAND ${Python_EXECUTABLE} -m pytest -q -p no:cacheprovider
                   ${CMAKE_CURRENT_SOURCE_DIR}/tests)
  set_tests_properties(python_module PROPERTIES TIMEOUT 600
    ENVIRONMENT "PYTHONPATH=${CMAKE_CURRENT_BINARY_DIR};STIFFMAP_BINARY=$<TARGET_FILE:stiffmap>;STIFFMAP_TEST_DIR=${CMAKE_CURRENT_BINARY_DIR}/test-output")
  add_dependencies(stiffmap_python stiffmap)
endif()
