# Installs a strata build tree into a fresh prefix, then configures, builds and runs the consumer
# project against that prefix only: once through find_package(strata), once compiled by hand with
# the flags of the installed strata.pc (pkg-config), as a Makefile user would.
#
#   cmake -DSTRATA_BINARY_DIR=<build> -DCONSUMER_SOURCE_DIR=<this dir> -DWORK_DIR=<scratch>
#         -DSTRATA_INSTALL_LIBDIR=<lib> -DSTRATA_VERSION=<x.y.z>
#         [-DCMAKE_CXX_COMPILER=<c++>] [-DCMAKE_BUILD_TYPE=<type>] -P run_consumer.cmake
foreach(v STRATA_BINARY_DIR CONSUMER_SOURCE_DIR WORK_DIR STRATA_INSTALL_LIBDIR STRATA_VERSION)
  if(NOT DEFINED ${v})
    message(FATAL_ERROR "run_consumer.cmake: -D${v}=... is required")
  endif()
endforeach()
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release)
endif()

set(prefix ${WORK_DIR}/prefix)
set(build ${WORK_DIR}/build)
file(REMOVE_RECURSE ${WORK_DIR})
file(MAKE_DIRECTORY ${WORK_DIR})

function(step name)
  execute_process(COMMAND ${ARGN} RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
  if(NOT rc EQUAL 0)
    message(FATAL_ERROR "consumer test: ${name} failed (${rc})\n${out}\n${err}")
  endif()
  message(STATUS "${name}: ok")
  if(name MATCHES "^run")
    message(STATUS "${out}")
  endif()
  set(step_output "${out}" PARENT_SCOPE)
endfunction()

step(install ${CMAKE_COMMAND} --install ${STRATA_BINARY_DIR} --prefix ${prefix} --config ${CMAKE_BUILD_TYPE})
# Only the public headers: not the kernels' layouts (kernels/shared.h) nor strata's internals.
file(GLOB_RECURSE installed_headers RELATIVE ${prefix} ${prefix}/*.h ${prefix}/*.hpp)
foreach(h IN LISTS installed_headers)
  if(NOT h MATCHES "/strata/(types|renderer|image_io|scene|error|opencl|reference|deep_image|environment|reflection|version)\\.hpp$")
    message(FATAL_ERROR "consumer test: the install has a header that is not public: ${h}")
  endif()
endforeach()

set(configure_args -S ${CONSUMER_SOURCE_DIR} -B ${build} -DCMAKE_PREFIX_PATH=${prefix}
    -DSTRATA_EXPECTED_PREFIX=${prefix} -DCMAKE_BUILD_TYPE=${CMAKE_BUILD_TYPE}
    -DCMAKE_FIND_USE_PACKAGE_REGISTRY=OFF)
if(CMAKE_CXX_COMPILER)
  list(APPEND configure_args -DCMAKE_CXX_COMPILER=${CMAKE_CXX_COMPILER})
endif()
step(configure ${CMAKE_COMMAND} ${configure_args})
step(build ${CMAKE_COMMAND} --build ${build} --config ${CMAKE_BUILD_TYPE})

find_program(consumer strata-consumer PATHS ${build} ${build}/${CMAKE_BUILD_TYPE} NO_DEFAULT_PATH REQUIRED)
step(run ${consumer})

# --- the same program through pkg-config only -----------------------------------------------------
find_program(PKG_CONFIG_EXECUTABLE pkg-config REQUIRED)
set(pc_dir ${prefix}/${STRATA_INSTALL_LIBDIR}/pkgconfig)
if(NOT EXISTS ${pc_dir}/strata.pc)
  message(FATAL_ERROR "consumer test: the install has no ${pc_dir}/strata.pc")
endif()
set(pc ${CMAKE_COMMAND} -E env PKG_CONFIG_PATH=${pc_dir} ${PKG_CONFIG_EXECUTABLE})
step(pkg-config-version ${pc} --modversion strata)
string(STRIP "${step_output}" pc_version)
if(NOT pc_version STREQUAL STRATA_VERSION)
  message(FATAL_ERROR "consumer test: strata.pc says version '${pc_version}', the project is ${STRATA_VERSION}")
endif()
step(pkg-config-cflags ${pc} --cflags strata)
separate_arguments(pc_cflags UNIX_COMMAND "${step_output}")
step(pkg-config-libs ${pc} --libs strata)
separate_arguments(pc_libs UNIX_COMMAND "${step_output}")
# the flags must point into the prefix (the .pc finds it relative to itself)
string(FIND "${pc_cflags}" "${prefix}/" at)
if(at LESS 0)
  message(FATAL_ERROR "consumer test: pkg-config --cflags strata (${pc_cflags}) does not point into ${prefix}")
endif()
set(cxx ${CMAKE_CXX_COMPILER})
if(NOT cxx)
  set(cxx c++)
endif()
set(pc_exe ${WORK_DIR}/strata-consumer-pkg-config)
# opencl_target.cpp without an OpenCL target of its own, as in the CMake build
step(build-pkg-config-cl-target ${cxx} -std=c++17 -O1 -c ${CONSUMER_SOURCE_DIR}/opencl_target.cpp ${pc_cflags}
     -o ${WORK_DIR}/opencl_target.o)
step(build-pkg-config ${cxx} -std=c++17 -O1 ${CONSUMER_SOURCE_DIR}/main.cpp ${WORK_DIR}/opencl_target.o
     -DCL_TARGET_OPENCL_VERSION=120 ${pc_cflags} ${pc_libs} -lOpenCL -Wl,-rpath,${prefix}/${STRATA_INSTALL_LIBDIR}
     -o ${pc_exe})
step(run-pkg-config ${pc_exe})
