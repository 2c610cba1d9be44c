# OpenGL-on-CPU baseline (Mesa llvmpipe through EGL surfaceless): static library
# strata_gl_baseline and the smoke/benchmark program strata-gl-check.
# Included from the top-level CMakeLists.txt (tests and bench use it); paths are relative to this file.
#
# Build: Debian libegl-dev (EGL headers + libEGL.so), libgl-dev (GL/glcorearb.h, KHR/khrplatform.h),
#        libopengl-dev (libOpenGL.so, for the OpenGL::OpenGL target).
# Run:   libegl1, libopengl0, libegl-mesa0 (EGL_MESA_platform_surfaceless), libgl1-mesa-dri
#        (swrast_dri.so = llvmpipe).
# GL entry points are loaded with eglGetProcAddress, so no loader library (epoxy/glad) is needed.

find_package(OpenGL REQUIRED COMPONENTS EGL OpenGL)

add_library(strata_gl_baseline STATIC
  ${CMAKE_CURRENT_LIST_DIR}/gl_baseline.cpp
  ${CMAKE_CURRENT_LIST_DIR}/gl_baseline.hpp)
target_include_directories(strata_gl_baseline PUBLIC ${CMAKE_CURRENT_LIST_DIR})
target_compile_features(strata_gl_baseline PUBLIC cxx_std_20)
target_link_libraries(strata_gl_baseline PUBLIC OpenGL::EGL OpenGL::OpenGL)
set_target_properties(strata_gl_baseline PROPERTIES POSITION_INDEPENDENT_CODE ON)

add_executable(strata-gl-check ${CMAKE_CURRENT_LIST_DIR}/gl_baseline_check.cpp)
target_link_libraries(strata-gl-check PRIVATE strata_gl_baseline)

if(DEFINED STRATA_WARNING_FLAGS)
  set(_strata_gl_warn ${STRATA_WARNING_FLAGS})
elseif(CMAKE_CXX_COMPILER_ID MATCHES "GNU|Clang")
  set(_strata_gl_warn -Wall -Wextra -Wpedantic -Wshadow)
endif()
target_compile_options(strata_gl_baseline PRIVATE ${_strata_gl_warn})
target_compile_options(strata-gl-check PRIVATE ${_strata_gl_warn})
unset(_strata_gl_warn)
