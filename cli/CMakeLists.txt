find_package(CLI11 REQUIRED)
add_executable(strata_cli main.cpp)
set_target_properties(strata_cli PROPERTIES OUTPUT_NAME strata
  INSTALL_RPATH "$ORIGIN/../${CMAKE_INSTALL_LIBDIR}")  # the installed CLI finds the installed library
target_compile_options(strata_cli PRIVATE ${STRATA_WARNING_FLAGS})
# OpenImageIO: the list of writable image formats for --help
target_link_libraries(strata_cli PRIVATE strata::strata CLI11::CLI11 nlohmann_json::nlohmann_json PkgConfig::OIIO)
install(TARGETS strata_cli RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
