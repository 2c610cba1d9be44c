# Installs a strata build tree into a fresh prefix, then configures, builds and runs the consumer
# project against that prefix only.
#
#   cmake -DSTRATA_BINARY_DIR=<build> -DCONSUMER_SOURCE_DIR=<this dir> -DWORK_DIR=<scratch>
#         [-DCMAKE_CXX_COMPILER=<c++>] [-DCMAKE_BUILD_TYPE=<type>] -P run_consumer.cmake
foreach(v STRATA_BINARY_DIR CONSUMER_SOURCE_DIR WORK_DIR)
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
  if(name STREQUAL "run")
    message(STATUS "${out}")
  endif()
endfunction()

step(install ${CMAKE_COMMAND} --install ${STRATA_BINARY_DIR} --prefix ${prefix} --config ${CMAKE_BUILD_TYPE})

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
