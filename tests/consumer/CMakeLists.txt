# A downstream project that uses an installed strata through find_package — what a user writes.
# Driven by run_consumer.cmake (the CTest test strata_install_consumer).
cmake_minimum_required(VERSION 3.25)
project(strata_consumer LANGUAGES CXX)

# Deliberately older than strata's headers need: strata::strata carries cxx_std_17 as a PUBLIC
# compile feature, which must raise this target's standard (a C++14 build of the headers fails).
set(CMAKE_CXX_STANDARD 14)

find_package(strata 0.1 REQUIRED)

# The test must exercise the installed package, not a build tree that happens to be visible.
if(DEFINED STRATA_EXPECTED_PREFIX)
  cmake_path(IS_PREFIX STRATA_EXPECTED_PREFIX "${strata_DIR}" NORMALIZE _strata_from_prefix)
  if(NOT _strata_from_prefix)
    message(FATAL_ERROR "strata was found at ${strata_DIR}, not under ${STRATA_EXPECTED_PREFIX}")
  endif()
endif()
message(STATUS "strata ${strata_VERSION} from ${strata_DIR}")

# The OpenCL interoperation (strata/opencl.hpp) is used with the host's own OpenCL: the C headers
# and the ICD loader, found the usual way.
find_package(OpenCL 1.2 REQUIRED)

add_executable(strata-consumer main.cpp)
target_compile_definitions(strata-consumer PRIVATE CL_TARGET_OPENCL_VERSION=120)
target_link_libraries(strata-consumer PRIVATE strata::strata OpenCL::OpenCL)

# Built without CL_TARGET_OPENCL_VERSION: strata/opencl.hpp, included first there, must leave the
# includer's OpenCL target alone (the headers' default, 3.0: clCreateCommandQueueWithProperties).
add_library(strata-consumer-cl-target OBJECT opencl_target.cpp)
target_link_libraries(strata-consumer-cl-target PRIVATE strata::strata OpenCL::OpenCL)
target_link_libraries(strata-consumer PRIVATE strata-consumer-cl-target)
