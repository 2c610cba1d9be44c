# strata_test_support: what the tests and the benchmarks both measure strata against.
#   reference_raster.*  the scalar reference rasterizer of docs/rasterization.md (the tests' exact
#                       reference; the bench's single-threaded exact baseline)
#   generated_scenes.*  scenes with controlled depth complexity (quads, interpenetrating,
#                       coplanar): the bench's scenes and the tests' pinned images
#   gl_baseline.*       the OpenGL-on-CPU baseline, Mesa llvmpipe through EGL surfaceless (the
#                       tests' coverage comparison; the bench's llvmpipe methods)
#   embree_allhits.*    the ray-traced exact compositor baseline: Embree 3 all hits per pixel
#                       (libembree-dev, found by the top-level CMakeLists.txt)
#   mesh_scenes.*       the bench's real meshes: glmark2-data's bunny, python-kivy-examples' Suzanne
# Added from the top-level CMakeLists.txt when the tests or the bench are built.
#
# Build: Debian libegl-dev (EGL headers + libEGL.so), libgl-dev (GL/glcorearb.h, KHR/khrplatform.h),
#        libopengl-dev (libOpenGL.so, for the OpenGL::OpenGL target).
# Run:   libegl1, libopengl0, libegl-mesa0 (EGL_MESA_platform_surfaceless), libgl1-mesa-dri
#        (swrast_dri.so = llvmpipe).
# GL entry points are loaded with eglGetProcAddress, so no loader library (epoxy/glad) is needed.
find_package(OpenGL REQUIRED COMPONENTS EGL OpenGL)

add_library(strata_test_support STATIC reference_raster.cpp reference_raster.hpp gl_baseline.cpp gl_baseline.hpp
  generated_scenes.cpp generated_scenes.hpp embree_allhits.cpp embree_allhits.hpp mesh_scenes.cpp mesh_scenes.hpp)
target_include_directories(strata_test_support PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_compile_features(strata_test_support PUBLIC cxx_std_20)
target_compile_options(strata_test_support PRIVATE ${STRATA_WARNING_FLAGS})
# The reference rasterizer must round exactly like the kernels (FP_CONTRACT OFF there):
# one IEEE binary32 rounding per operation, no fused multiply-add.
set_source_files_properties(reference_raster.cpp PROPERTIES COMPILE_OPTIONS "-ffp-contract=off")
target_link_libraries(strata_test_support PUBLIC strata::strata glm::glm OpenGL::EGL OpenGL::OpenGL
  PRIVATE embree nlohmann_json::nlohmann_json)
set_target_properties(strata_test_support PROPERTIES POSITION_INDEPENDENT_CODE ON)
