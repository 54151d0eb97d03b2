# FindCHOLMOD: defines CHOLMOD::CHOLMOD. Uses SuiteSparse::CHOLMOD where a newer
# SuiteSparse (>= 7) ships its own CMake config; Debian 12's 5.12 does not.
include(FindPackageHandleStandardArgs)

find_package(CHOLMOD CONFIG QUIET NO_MODULE)
if(TARGET SuiteSparse::CHOLMOD)
  if(NOT TARGET CHOLMOD::CHOLMOD)
    add_library(CHOLMOD::CHOLMOD INTERFACE IMPORTED)
    target_link_libraries(CHOLMOD::CHOLMOD INTERFACE SuiteSparse::CHOLMOD)
  endif()
  set(CHOLMOD_FOUND TRUE)
  return()
endif()

find_path(CHOLMOD_INCLUDE_DIR cholmod.h PATH_SUFFIXES suitesparse)
find_library(CHOLMOD_LIBRARY cholmod)
foreach(dep suitesparseconfig amd camd colamd ccolamd)
  string(TOUPPER ${dep} DEP)
  find_library(CHOLMOD_${DEP}_LIBRARY ${dep})
  list(APPEND CHOLMOD_DEP_VARS CHOLMOD_${DEP}_LIBRARY)
endforeach()

if(CHOLMOD_INCLUDE_DIR AND EXISTS "${CHOLMOD_INCLUDE_DIR}/cholmod_core.h")
  file(STRINGS "${CHOLMOD_INCLUDE_DIR}/cholmod_core.h" _v REGEX "#define CHOLMOD_(MAIN|SUB|SUBSUB)_VERSION")
  string(REGEX REPLACE ".*MAIN_VERSION[ \t]+([0-9]+).*" "\\1" _maj "${_v}")
  string(REGEX REPLACE ".*[^B]SUB_VERSION[ \t]+([0-9]+).*" "\\1" _min "${_v}")
  string(REGEX REPLACE ".*SUBSUB_VERSION[ \t]+([0-9]+).*" "\\1" _pat "${_v}")
  set(CHOLMOD_VERSION "${_maj}.${_min}.${_pat}")
endif()

find_package_handle_standard_args(CHOLMOD
  REQUIRED_VARS CHOLMOD_LIBRARY CHOLMOD_INCLUDE_DIR ${CHOLMOD_DEP_VARS}
  VERSION_VAR CHOLMOD_VERSION)

if(CHOLMOD_FOUND AND NOT TARGET CHOLMOD::CHOLMOD)
  add_library(CHOLMOD::CHOLMOD UNKNOWN IMPORTED)
  set_target_properties(CHOLMOD::CHOLMOD PROPERTIES
    IMPORTED_LOCATION "${CHOLMOD_LIBRARY}"
    INTERFACE_INCLUDE_DIRECTORIES "${CHOLMOD_INCLUDE_DIR}")
  set(_deps)
  foreach(v ${CHOLMOD_DEP_VARS})
    list(APPEND _deps "${${v}}")
  endforeach()
  target_link_libraries(CHOLMOD::CHOLMOD INTERFACE ${_deps})
endif()
mark_as_advanced(CHOLMOD_INCLUDE_DIR CHOLMOD_LIBRARY ${CHOLMOD_DEP_VARS})
