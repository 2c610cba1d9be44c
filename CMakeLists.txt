cmake_minimum_required(VERSION 3.25)
project(strata VERSION 0.1.0 DESCRIPTION "OpenCL compute compositor: transparency and reflection on CPUs" LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(BUILD_SHARED_LIBS "Build strata as a shared library" ON)
option(STRATA_BUILD_CLI "Build the strata command-line tool" ON)
option(STRATA_BUILD_TESTS "Build the test suite (GoogleTest, runs on PoCL)" ON)
option(STRATA_BUILD_BENCH "Build strata-bench and the micro-benchmarks" ON)
option(STRATA_BUILD_EXAMPLES "Build the example programs (examples/)" ON)
option(STRATA_BUILD_EXPERIMENTS "Build the design experiments in experiments/ (needs STRATA_BUILD_BENCH)" OFF)
option(STRATA_WARNINGS_AS_ERRORS "Treat compiler warnings as errors" OFF)
set(STRATA_SANITIZE "" CACHE STRING "Sanitizers for strata's own targets, e.g. address,undefined (cmake/sanitize.cmake)")
include(cmake/sanitize.cmake)

include(GNUInstallDirs)
include(CMakePackageConfigHelpers)

find_package(OpenCL 1.2 REQUIRED)
find_package(OpenCLHeaders REQUIRED)
find_package(OpenCLHeadersCpp REQUIRED)
find_package(glm REQUIRED)
find_package(nlohmann_json 3.10 REQUIRED)
find_package(assimp REQUIRED)
# Debian's OpenImageIO CMake config names OpenCV paths that only exist with libopencv-dev;
# its pkg-config file is exact.
find_package(PkgConfig REQUIRED)
pkg_check_modules(OIIO REQUIRED IMPORTED_TARGET OpenImageIO)
find_package(OpenEXR 3 REQUIRED)  # deep images (host/deep_image.cpp)
find_package(embree 3 REQUIRED)  # the ray-traced reflection reference (host/raytrace.cpp)

set(STRATA_WARNING_FLAGS -Wall -Wextra -Wpedantic -Wshadow -Wconversion -Wno-sign-conversion)
if(STRATA_WARNINGS_AS_ERRORS)
  list(APPEND STRATA_WARNING_FLAGS -Werror)
endif()

# --- kernels: plain OpenCL C embedded into the library ------------------------------------------
set(STRATA_KERNEL_FILES
  ${CMAKE_CURRENT_SOURCE_DIR}/kernels/shared.h
  ${CMAKE_CURRENT_SOURCE_DIR}/kernels/common.cl
  ${CMAKE_CURRENT_SOURCE_DIR}/kernels/lanes.cl
  ${CMAKE_CURRENT_SOURCE_DIR}/kernels/scan.cl
  ${CMAKE_CURRENT_SOURCE_DIR}/kernels/setup.cl
  ${CMAKE_CURRENT_SOURCE_DIR}/kernels/binning.cl
  ${CMAKE_CURRENT_SOURCE_DIR}/kernels/shade.cl
  ${CMAKE_CURRENT_SOURCE_DIR}/kernels/shade_row.inc.cl
  ${CMAKE_CURRENT_SOURCE_DIR}/kernels/texture.h
  ${CMAKE_CURRENT_SOURCE_DIR}/kernels/texture_sample.inc.cl
  ${CMAKE_CURRENT_SOURCE_DIR}/kernels/tile.cl
  ${CMAKE_CURRENT_SOURCE_DIR}/kernels/blend.cl
  ${CMAKE_CURRENT_SOURCE_DIR}/kernels/layer.cl
  ${CMAKE_CURRENT_SOURCE_DIR}/kernels/fragments.cl
  ${CMAKE_CURRENT_SOURCE_DIR}/kernels/methods/abuffer.cl
  ${CMAKE_CURRENT_SOURCE_DIR}/kernels/methods/bsp.cl
  ${CMAKE_CURRENT_SOURCE_DIR}/kernels/methods/dual_peel.cl
  ${CMAKE_CURRENT_SOURCE_DIR}/kernels/methods/kbuffer.cl
  ${CMAKE_CURRENT_SOURCE_DIR}/kernels/methods/mboit.cl
  ${CMAKE_CURRENT_SOURCE_DIR}/kernels/methods/peel.cl
  ${CMAKE_CURRENT_SOURCE_DIR}/kernels/methods/stipple.cl
  ${CMAKE_CURRENT_SOURCE_DIR}/kernels/methods/wboit.cl
  ${CMAKE_CURRENT_SOURCE_DIR}/kernels/planar_reflection.cl
  ${CMAKE_CURRENT_SOURCE_DIR}/kernels/envmap.cl
  ${CMAKE_CURRENT_SOURCE_DIR}/kernels/glossy.cl
  ${CMAKE_CURRENT_SOURCE_DIR}/kernels/resolve.cl
)
set(STRATA_EMBEDDED ${CMAKE_CURRENT_BINARY_DIR}/generated/embedded_kernels.cpp)
add_custom_command(
  OUTPUT ${STRATA_EMBEDDED}
  COMMAND ${CMAKE_COMMAND} -DOUT=${STRATA_EMBEDDED} "-DFILES=${STRATA_KERNEL_FILES}"
          -P ${CMAKE_CURRENT_SOURCE_DIR}/cmake/embed_kernels.cmake
  DEPENDS ${STRATA_KERNEL_FILES} ${CMAKE_CURRENT_SOURCE_DIR}/cmake/embed_kernels.cmake
  COMMENT "Embedding OpenCL kernels"
  VERBATIM)

# --- the library --------------------------------------------------------------------------------
add_library(strata)
add_library(strata::strata ALIAS strata)
# strata/version.hpp: the version macros, from project(VERSION); strata::version() in host/version.cpp
configure_file(cmake/version.hpp.in ${CMAKE_CURRENT_BINARY_DIR}/generated/include/strata/version.hpp @ONLY)
target_sources(strata PRIVATE ${STRATA_EMBEDDED} ${CMAKE_CURRENT_SOURCE_DIR}/host/version.cpp)
add_subdirectory(host)
add_subdirectory(scene)
target_include_directories(strata
  PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
         $<BUILD_INTERFACE:${CMAKE_CURRENT_BINARY_DIR}/generated/include> $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>
  PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/host ${CMAKE_CURRENT_SOURCE_DIR}/scene ${CMAKE_CURRENT_SOURCE_DIR}/kernels)
target_compile_definitions(strata PRIVATE CL_HPP_TARGET_OPENCL_VERSION=120 CL_HPP_MINIMUM_OPENCL_VERSION=120
  CL_TARGET_OPENCL_VERSION=120)
# The public headers use C++17 (std::optional in deep_image.hpp): a consumer compiles them
# with at least that, whatever its own CMAKE_CXX_STANDARD (tests/consumer checks it with 14).
target_compile_features(strata PUBLIC cxx_std_17)
target_compile_options(strata PRIVATE ${STRATA_WARNING_FLAGS})
target_link_libraries(strata PRIVATE OpenCL::OpenCL OpenCL::HeadersCpp glm::glm nlohmann_json::nlohmann_json
  PkgConfig::OIIO assimp::assimp)
target_link_libraries(strata PRIVATE OpenEXR::OpenEXR embree)
set_target_properties(strata PROPERTIES VERSION ${PROJECT_VERSION} SOVERSION ${PROJECT_VERSION_MAJOR}
  EXPORT_NAME strata)

if(STRATA_BUILD_CLI)
  add_subdirectory(cli)
endif()
# The reference rasterizer and the OpenGL baseline (Mesa llvmpipe): what both the tests and the
# benchmarks compare strata with (testsupport/, the static library strata_test_support).
if(STRATA_BUILD_TESTS OR STRATA_BUILD_BENCH)
  add_subdirectory(testsupport)
endif()
if(STRATA_BUILD_BENCH)
  add_subdirectory(bench)
endif()
if(STRATA_BUILD_EXAMPLES)
  add_subdirectory(examples)
endif()
if(STRATA_BUILD_EXPERIMENTS)
  if(NOT STRATA_BUILD_BENCH)
    message(FATAL_ERROR "STRATA_BUILD_EXPERIMENTS needs STRATA_BUILD_BENCH (the experiments use its generated scenes)")
  endif()
  add_subdirectory(experiments)
endif()
if(STRATA_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()

# --- install and package config -----------------------------------------------------------------
install(TARGETS strata EXPORT strataTargets
  ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR} LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}
  RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
install(DIRECTORY include/strata DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/generated/include/strata/version.hpp
  DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/strata)
install(EXPORT strataTargets NAMESPACE strata:: DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/strata)
configure_package_config_file(cmake/strataConfig.cmake.in ${CMAKE_CURRENT_BINARY_DIR}/strataConfig.cmake
  INSTALL_DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/strata)
write_basic_package_version_file(${CMAKE_CURRENT_BINARY_DIR}/strataConfigVersion.cmake
  COMPATIBILITY SameMinorVersion)
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/strataConfig.cmake ${CMAKE_CURRENT_BINARY_DIR}/strataConfigVersion.cmake
  DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/strata)

# pkg-config: <libdir>/pkgconfig/strata.pc, with the prefix relative to the file itself
if(IS_ABSOLUTE "${CMAKE_INSTALL_LIBDIR}")
  message(FATAL_ERROR "strata.pc needs a relative CMAKE_INSTALL_LIBDIR (got ${CMAKE_INSTALL_LIBDIR})")
endif()
file(RELATIVE_PATH STRATA_PC_TO_PREFIX "/prefix/${CMAKE_INSTALL_LIBDIR}/pkgconfig" "/prefix")
string(REGEX REPLACE "/$" "" STRATA_PC_TO_PREFIX "${STRATA_PC_TO_PREFIX}")
configure_file(cmake/strata.pc.in ${CMAKE_CURRENT_BINARY_DIR}/strata.pc @ONLY)
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/strata.pc DESTINATION ${CMAKE_INSTALL_LIBDIR}/pkgconfig)
install(FILES LICENSE DESTINATION ${CMAKE_INSTALL_DATADIR}/doc/strata)
