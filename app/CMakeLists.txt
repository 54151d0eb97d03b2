file(GLOB app_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_executable(stiffmap ${app_sources})
target_link_libraries(stiffmap PRIVATE jobs CLI11::CLI11 stiffmap_warnings)
install(TARGETS stiffmap RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
