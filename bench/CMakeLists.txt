# One Google Benchmark program per bench/bench_<module>.cpp.
file(GLOB benches CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/bench_*.cpp)
foreach(src ${benches})
  get_filename_component(name ${src} NAME_WE)
  string(REPLACE "bench_" "" module ${name})
  add_executable(${name} ${src})
  set(lib jobs)
  if(module STREQUAL "render")
    set(lib output)  # the renderer alone: no solver libraries to build
  elseif(module STREQUAL "lumped")
    set(lib lumped)  # the lumped model and the mechanism alone
  elseif(module STREQUAL "fem")
    set(lib fem)  # the FE core alone
  endif()
  target_link_libraries(${name} PRIVATE ${lib} benchmark::benchmark stiffmap_warnings)
endforeach()
