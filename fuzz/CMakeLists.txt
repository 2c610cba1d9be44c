# strata's fuzzers: the scene loader (scene_loader_fuzz) and code-built scenes with edits
# (scene_api_fuzz); libFuzzer with AddressSanitizer and UndefinedBehaviorSanitizer.
# A project of its own (the main build uses GCC; libFuzzer needs clang):
#   CC=clang CXX=clang++ cmake -S fuzz -B build-fuzz -DSTRATA_FUZZ=ON && cmake --build build-fuzz
# scripts/fuzz does that and runs it for a bounded time (docs/reliability.md).
cmake_minimum_required(VERSION 3.25)
project(strata_fuzz LANGUAGES CXX)

option(STRATA_FUZZ "Build the libFuzzer targets (needs clang)" ON)
if(NOT STRATA_FUZZ)
  return()
endif()
if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
  message(FATAL_ERROR "the fuzzer needs clang (libFuzzer): configure with CXX=clang++, not ${CMAKE_CXX_COMPILER_ID}")
endif()

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE RelWithDebInfo CACHE STRING "Build type" FORCE)
endif()
get_filename_component(STRATA_ROOT ${CMAKE_CURRENT_SOURCE_DIR}/.. ABSOLUTE)

find_package(glm REQUIRED)
find_package(nlohmann_json 3.10 REQUIRED)
find_package(assimp REQUIRED)
find_package(PkgConfig REQUIRED)
pkg_check_modules(OIIO REQUIRED IMPORTED_TARGET OpenImageIO)
find_package(OpenCL 1.2 REQUIRED)
find_package(OpenCLHeaders REQUIRED)
find_package(OpenCLHeadersCpp REQUIRED)

# The scene loader and what it calls: JSON scenes, meshes (Assimp), primitives, environment-map
# files (OpenImageIO), the validation (scene/validate.cpp). host/environment_map.cpp also holds
# the maps' device conversion, which brings host/runtime.cpp and the embedded kernels into the
# link; the fuzzers never call OpenCL. For scene_api_fuzz, the Renderer's host-side work: the key
# ids (host/key_ids.cpp, which takes the kernels' material layout from host/pipeline.cpp) and
# set_object_transform's host half (host/scene_edit.cpp), and the scene's texture pool
# (host/texture.cpp) that the device scene builds on upload.
file(GLOB STRATA_KERNEL_FILES ${STRATA_ROOT}/kernels/*.cl)
list(PREPEND STRATA_KERNEL_FILES ${STRATA_ROOT}/kernels/shared.h ${STRATA_ROOT}/kernels/texture.h)
set(STRATA_EMBEDDED ${CMAKE_CURRENT_BINARY_DIR}/generated/embedded_kernels.cpp)
add_custom_command(
  OUTPUT ${STRATA_EMBEDDED}
  COMMAND ${CMAKE_COMMAND} -DOUT=${STRATA_EMBEDDED} "-DFILES=${STRATA_KERNEL_FILES}"
          -P ${STRATA_ROOT}/cmake/embed_kernels.cmake
  DEPENDS ${STRATA_KERNEL_FILES} ${STRATA_ROOT}/cmake/embed_kernels.cmake
  VERBATIM)

set(STRATA_SANITIZERS -fsanitize=address,undefined -fno-sanitize-recover=undefined -fno-omit-frame-pointer)
add_library(strata_scene_fuzzable STATIC
  ${STRATA_ROOT}/scene/scene_loader.cpp
  ${STRATA_ROOT}/scene/default_scene.cpp
  ${STRATA_ROOT}/scene/json_positions.cpp
  ${STRATA_ROOT}/scene/mesh_import.cpp
  ${STRATA_ROOT}/scene/primitives.cpp
  ${STRATA_ROOT}/scene/validate.cpp
  ${STRATA_ROOT}/host/key_ids.cpp
  ${STRATA_ROOT}/host/device_scene.cpp
  ${STRATA_ROOT}/host/texture.cpp
  ${STRATA_ROOT}/host/pipeline.cpp
  ${STRATA_ROOT}/host/options.cpp
  ${STRATA_ROOT}/host/scene_edit.cpp
  ${STRATA_ROOT}/host/environment_map.cpp
  ${STRATA_ROOT}/host/image_io.cpp
  ${STRATA_ROOT}/host/runtime.cpp
  ${STRATA_EMBEDDED})
target_include_directories(strata_scene_fuzzable PUBLIC ${STRATA_ROOT}/include PRIVATE ${STRATA_ROOT}/scene ${STRATA_ROOT}/host
  ${STRATA_ROOT}/kernels)
target_compile_definitions(strata_scene_fuzzable PRIVATE CL_HPP_TARGET_OPENCL_VERSION=120 CL_HPP_MINIMUM_OPENCL_VERSION=120
  CL_TARGET_OPENCL_VERSION=120 STRATA_VERSION="fuzz")
# Coverage instrumentation for libFuzzer without its main(); sanitizers on strata's code only.
target_compile_options(strata_scene_fuzzable PRIVATE ${STRATA_SANITIZERS} -fsanitize=fuzzer-no-link)
target_link_libraries(strata_scene_fuzzable PUBLIC glm::glm nlohmann_json::nlohmann_json assimp::assimp PkgConfig::OIIO
  OpenCL::OpenCL OpenCL::HeadersCpp)

add_executable(scene_loader_fuzz scene_loader_fuzz.cpp)
target_include_directories(scene_loader_fuzz PRIVATE ${STRATA_ROOT}/include)
target_compile_options(scene_loader_fuzz PRIVATE ${STRATA_SANITIZERS} -fsanitize=fuzzer)
target_link_options(scene_loader_fuzz PRIVATE ${STRATA_SANITIZERS} -fsanitize=fuzzer)
target_link_libraries(scene_loader_fuzz PRIVATE strata_scene_fuzzable)

# Code-built scenes and edit sequences (fuzz/scene_api_fuzz.cpp): validate, the Renderer
# constructor's host-side work and the edits' checks, without a device.
add_executable(scene_api_fuzz scene_api_fuzz.cpp)
target_include_directories(scene_api_fuzz PRIVATE ${STRATA_ROOT}/include ${STRATA_ROOT}/scene ${STRATA_ROOT}/host
  ${STRATA_ROOT}/kernels)
target_compile_definitions(scene_api_fuzz PRIVATE CL_HPP_TARGET_OPENCL_VERSION=120 CL_HPP_MINIMUM_OPENCL_VERSION=120
  CL_TARGET_OPENCL_VERSION=120)
target_compile_options(scene_api_fuzz PRIVATE ${STRATA_SANITIZERS} -fsanitize=fuzzer)
target_link_options(scene_api_fuzz PRIVATE ${STRATA_SANITIZERS} -fsanitize=fuzzer)
target_link_libraries(scene_api_fuzz PRIVATE strata_scene_fuzzable)
