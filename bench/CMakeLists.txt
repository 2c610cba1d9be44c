# strata-bench and the micro-benchmarks
# Generated scenes shared by the bench programs.
add_library(strata_bench_scenes STATIC generated_scenes.cpp)
target_compile_options(strata_bench_scenes PRIVATE ${STRATA_WARNING_FLAGS})
target_link_libraries(strata_bench_scenes PUBLIC strata::strata PRIVATE glm::glm)
target_include_directories(strata_bench_scenes PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})

add_executable(strata-raster-bench raster_bench.cpp)
target_compile_options(strata-raster-bench PRIVATE ${STRATA_WARNING_FLAGS})
target_include_directories(strata-raster-bench PRIVATE ${PROJECT_SOURCE_DIR}/host)
target_compile_definitions(strata-raster-bench PRIVATE CL_HPP_TARGET_OPENCL_VERSION=120 CL_HPP_MINIMUM_OPENCL_VERSION=120
  CL_TARGET_OPENCL_VERSION=120)
target_link_libraries(strata-raster-bench PRIVATE OpenCL::OpenCL OpenCL::HeadersCpp strata_bench_scenes strata::strata strata_gl_baseline glm::glm nlohmann_json::nlohmann_json)

# strata-kernel-shapes: the raster inner loop in several kernel shapes (docs/kernel-shapes.md).
# Its kernels are read from bench/shapes/ in the source tree at run time.
add_executable(strata-kernel-shapes kernel_shapes.cpp)
target_compile_options(strata-kernel-shapes PRIVATE ${STRATA_WARNING_FLAGS})
target_include_directories(strata-kernel-shapes PRIVATE ${PROJECT_SOURCE_DIR}/host ${PROJECT_SOURCE_DIR}/include)
target_compile_definitions(strata-kernel-shapes PRIVATE CL_HPP_TARGET_OPENCL_VERSION=120
  CL_HPP_MINIMUM_OPENCL_VERSION=120 CL_TARGET_OPENCL_VERSION=120 STRATA_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
target_link_libraries(strata-kernel-shapes PRIVATE strata_bench_scenes strata::strata OpenCL::OpenCL OpenCL::HeadersCpp glm::glm)
