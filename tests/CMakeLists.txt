find_package(GTest REQUIRED)
include(GoogleTest)
add_executable(strata_tests
  scene_test.cpp
  raster_test.cpp
  gl_coverage_test.cpp
  reference_raster.cpp
  reference_raster_test.cpp
)
target_compile_options(strata_tests PRIVATE ${STRATA_WARNING_FLAGS})
# The reference rasterizer must round exactly like the kernels (FP_CONTRACT OFF there).
set_source_files_properties(reference_raster.cpp PROPERTIES COMPILE_OPTIONS "-ffp-contract=off")
target_compile_definitions(strata_tests PRIVATE STRATA_TEST_DATA_DIR="${CMAKE_CURRENT_SOURCE_DIR}/data")
target_include_directories(strata_tests PRIVATE ${PROJECT_SOURCE_DIR}/scene ${PROJECT_SOURCE_DIR}/host ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(strata_tests PRIVATE strata::strata strata_gl_baseline GTest::gtest_main glm::glm nlohmann_json::nlohmann_json)
gtest_discover_tests(strata_tests DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 600)
