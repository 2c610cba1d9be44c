# strata-kernel-shapes: the raster inner loop in several kernel shapes, and the exact method's
# tile kernel against fragment lists (docs/kernel-shapes.md). An experiment, not part of the
# product: built only with -DSTRATA_BUILD_EXPERIMENTS=ON, never run by CTest. It goes below the
# public API (host/ headers) and reads its kernels from shapes/ in the source tree at run time.
add_executable(strata-kernel-shapes kernel_shapes.cpp)
target_compile_options(strata-kernel-shapes PRIVATE ${STRATA_WARNING_FLAGS})
target_include_directories(strata-kernel-shapes PRIVATE ${PROJECT_SOURCE_DIR}/host ${PROJECT_SOURCE_DIR}/kernels)
target_compile_definitions(strata-kernel-shapes PRIVATE CL_HPP_TARGET_OPENCL_VERSION=120
  CL_HPP_MINIMUM_OPENCL_VERSION=120 CL_TARGET_OPENCL_VERSION=120 STRATA_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
target_link_libraries(strata-kernel-shapes PRIVATE strata_test_support strata::strata OpenCL::OpenCL OpenCL::HeadersCpp glm::glm)
