# strata-bench and the micro-benchmarks
add_executable(strata-raster-bench raster_bench.cpp)
target_compile_options(strata-raster-bench PRIVATE ${STRATA_WARNING_FLAGS})
target_link_libraries(strata-raster-bench PRIVATE strata::strata strata_gl_baseline glm::glm nlohmann_json::nlohmann_json)
