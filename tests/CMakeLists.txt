find_package(GTest REQUIRED)
include(GoogleTest)
add_executable(strata_tests
  scene_test.cpp
  raster_test.cpp
  shading_test.cpp
  runtime_test.cpp
  reference_test.cpp
  transparency_test.cpp
  mboit_test.cpp
  planar_reflection_test.cpp
  composition_test.cpp
  envmap_shading_test.cpp
  gl_coverage_test.cpp
  reference_raster_test.cpp
  deep_image_test.cpp
  bsp_tree_test.cpp
  environment_map_test.cpp
  raytrace_test.cpp
  texture_test.cpp
  hostile_input_test.cpp
  determinism_test.cpp
  api_test.cpp
  validation_test.cpp
  conventions_test.cpp
  pinned_images_test.cpp
  antialias_test.cpp
  import_test.cpp
  gltf_scene_test.cpp
  tint_test.cpp
  glossy_test.cpp
  rough_mirror_test.cpp
)
target_compile_options(strata_tests PRIVATE ${STRATA_WARNING_FLAGS})
target_compile_definitions(strata_tests PRIVATE STRATA_TEST_DATA_DIR="${CMAKE_CURRENT_SOURCE_DIR}/data"
  STRATA_SOURCE_DIR="${PROJECT_SOURCE_DIR}" CL_HPP_TARGET_OPENCL_VERSION=120 CL_HPP_MINIMUM_OPENCL_VERSION=120 CL_TARGET_OPENCL_VERSION=120)
target_include_directories(strata_tests PRIVATE ${PROJECT_SOURCE_DIR}/scene ${PROJECT_SOURCE_DIR}/host ${PROJECT_SOURCE_DIR}/kernels
  ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(strata_tests PRIVATE strata::strata strata_test_support PkgConfig::OIIO OpenCL::OpenCL OpenCL::HeadersCpp GTest::gtest_main glm::glm nlohmann_json::nlohmann_json OpenEXR::OpenEXR)
gtest_discover_tests(strata_tests DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 600)

# --- the command line, run as a child process (cli_test.cpp) -------------------------------------
if(TARGET strata_cli)
  target_sources(strata_tests PRIVATE cli_test.cpp)
  target_compile_definitions(strata_tests PRIVATE STRATA_CLI_PATH="$<TARGET_FILE:strata_cli>")
  target_link_libraries(strata_tests PRIVATE PkgConfig::OIIO)  # reads the CLI's images as stored
  add_dependencies(strata_tests strata_cli)
endif()

# --- the installed package: install this build tree into a scratch prefix, then configure, build
# and run tests/consumer against it with find_package(strata) -------------------------------------
add_test(NAME strata_install_consumer
  COMMAND ${CMAKE_COMMAND}
    -DSTRATA_BINARY_DIR=${PROJECT_BINARY_DIR}
    -DCONSUMER_SOURCE_DIR=${CMAKE_CURRENT_SOURCE_DIR}/consumer
    -DWORK_DIR=${CMAKE_CURRENT_BINARY_DIR}/consumer-test
    -DSTRATA_INSTALL_LIBDIR=${CMAKE_INSTALL_LIBDIR}
    -DSTRATA_VERSION=${PROJECT_VERSION}
    -DCMAKE_CXX_COMPILER=${CMAKE_CXX_COMPILER}
    -DCMAKE_BUILD_TYPE=$<IF:$<CONFIG:>,Release,$<CONFIG>>
    -P ${CMAKE_CURRENT_SOURCE_DIR}/consumer/run_consumer.cmake)
set_tests_properties(strata_install_consumer PROPERTIES TIMEOUT 300 RUN_SERIAL TRUE)

# --- the example program renders the demo scene end to end ---------------------------------------
if(TARGET strata-example-render)
  add_test(NAME strata_example_render
    COMMAND strata-example-render - opaque ${CMAKE_CURRENT_BINARY_DIR}/strata-example-render.png)
  set_tests_properties(strata_example_render PROPERTIES TIMEOUT 120)
endif()
if(TARGET strata-example-two-methods)
  add_test(NAME strata_example_two_methods COMMAND strata-example-two-methods wboit ${CMAKE_CURRENT_BINARY_DIR})
  set_tests_properties(strata_example_two_methods PROPERTIES TIMEOUT 120
    PASS_REGULAR_EXPRESSION "orbit 3: [0-9.]+ ms, program builds 0, scene bytes uploaded 0")
endif()

# --- scripts/run prints its usage before any setup or build ---------------------------------------
add_test(NAME strata_scripts_run_usage COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/scripts_run_test.sh ${PROJECT_SOURCE_DIR})
set_tests_properties(strata_scripts_run_usage PROPERTIES TIMEOUT 60)

# --- bench/charts.py: titles in words, legends, units, the exact band, labels without overlaps,
# checked from the figures' text boxes (matplotlib, Agg) on a fixture ------------------------------
find_program(STRATA_PYTHON3 NAMES python3 PATHS /usr/bin NO_DEFAULT_PATH)  # Debian's, with matplotlib
if(STRATA_PYTHON3)
  add_test(NAME strata_charts COMMAND ${STRATA_PYTHON3} ${CMAKE_CURRENT_SOURCE_DIR}/charts_test.py)
  set_tests_properties(strata_charts PROPERTIES TIMEOUT 120 ENVIRONMENT MPLBACKEND=Agg)
endif()
