# strata-bench and the micro-benchmarks
# The streaming bound (streaming_bound.cpp): the bench's own kernel, bench/kernels/stream_blend.cl,
# embedded as a string at build time and built as a program of its own through strata's runtime.
set(_bench_kernels ${CMAKE_CURRENT_BINARY_DIR}/generated)
add_custom_command(
  OUTPUT ${_bench_kernels}/stream_blend_cl.hpp
  COMMAND ${CMAKE_COMMAND} -DIN=${CMAKE_CURRENT_SOURCE_DIR}/kernels/stream_blend.cl
          -DOUT=${_bench_kernels}/stream_blend_cl.hpp -DNAME=kStreamBlendSource
          -P ${CMAKE_CURRENT_SOURCE_DIR}/kernels/embed.cmake
  DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/kernels/stream_blend.cl ${CMAKE_CURRENT_SOURCE_DIR}/kernels/embed.cmake
  COMMENT "Embedding bench/kernels/stream_blend.cl"
  VERBATIM)
add_library(strata_bench_bound STATIC streaming_bound.cpp ${_bench_kernels}/stream_blend_cl.hpp)
target_compile_options(strata_bench_bound PRIVATE ${STRATA_WARNING_FLAGS})
target_include_directories(strata_bench_bound PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}
  PRIVATE ${PROJECT_SOURCE_DIR}/host ${_bench_kernels})
target_compile_definitions(strata_bench_bound PRIVATE CL_HPP_TARGET_OPENCL_VERSION=120 CL_HPP_MINIMUM_OPENCL_VERSION=120
  CL_TARGET_OPENCL_VERSION=120)
target_link_libraries(strata_bench_bound PUBLIC strata::strata PRIVATE OpenCL::OpenCL OpenCL::HeadersCpp)

# strata-gl-check: smoke test and numbers for the OpenGL-on-CPU baseline alone.
add_executable(strata-gl-check gl_baseline_check.cpp)
target_compile_options(strata-gl-check PRIVATE ${STRATA_WARNING_FLAGS})
target_link_libraries(strata-gl-check PRIVATE strata_test_support)

add_executable(strata-raster-bench raster_bench.cpp)
target_compile_options(strata-raster-bench PRIVATE ${STRATA_WARNING_FLAGS})
target_include_directories(strata-raster-bench PRIVATE ${PROJECT_SOURCE_DIR}/host ${PROJECT_SOURCE_DIR}/kernels)
target_compile_definitions(strata-raster-bench PRIVATE CL_HPP_TARGET_OPENCL_VERSION=120 CL_HPP_MINIMUM_OPENCL_VERSION=120
  CL_TARGET_OPENCL_VERSION=120)
find_package(CLI11 REQUIRED)
target_link_libraries(strata-raster-bench PRIVATE OpenCL::OpenCL OpenCL::HeadersCpp strata_bench_bound strata::strata strata_test_support glm::glm nlohmann_json::nlohmann_json CLI11::CLI11)

# strata-bench: the benchmark suite (docs/benchmark.md). The single-threaded exact baseline is
# the scalar reference rasterizer of strata_test_support (testsupport/).
find_package(CLI11 REQUIRED)
execute_process(COMMAND git -C ${PROJECT_SOURCE_DIR} rev-parse HEAD OUTPUT_VARIABLE STRATA_GIT_REVISION
  OUTPUT_STRIP_TRAILING_WHITESPACE ERROR_QUIET RESULT_VARIABLE _strata_git_status)
if(NOT _strata_git_status EQUAL 0)
  set(STRATA_GIT_REVISION "")
endif()
add_executable(strata-bench strata_bench.cpp suite.cpp metrics.cpp results.cpp cpu_exact.cpp steady_state.cpp
  samples_cost.cpp)
target_compile_options(strata-bench PRIVATE ${STRATA_WARNING_FLAGS})
target_include_directories(strata-bench PRIVATE ${PROJECT_SOURCE_DIR}/host ${PROJECT_SOURCE_DIR}/kernels)
target_compile_definitions(strata-bench PRIVATE CL_HPP_TARGET_OPENCL_VERSION=120 CL_HPP_MINIMUM_OPENCL_VERSION=120
  CL_TARGET_OPENCL_VERSION=120 STRATA_SOURCE_DIR="${PROJECT_SOURCE_DIR}" STRATA_BENCH_DIR="${CMAKE_CURRENT_SOURCE_DIR}"
  STRATA_GIT_REVISION="${STRATA_GIT_REVISION}")
if(TARGET strata_cli)  # steady-state compares with the CLI's frames
  target_compile_definitions(strata-bench PRIVATE STRATA_CLI_PATH="$<TARGET_FILE:strata_cli>")
  add_dependencies(strata-bench strata_cli)
endif()
target_link_libraries(strata-bench PRIVATE strata_bench_bound strata::strata strata_test_support CLI11::CLI11
  nlohmann_json::nlohmann_json glm::glm OpenCL::OpenCL OpenCL::HeadersCpp)

# The smoke suite end to end: a full run, its two shards and their merge, then every field of
# each results folder checked, and the merged runs against the unsharded ones.
if(STRATA_BUILD_TESTS)
  enable_testing()
  set(_bench_test_dir ${CMAKE_CURRENT_BINARY_DIR}/bench-smoke)
  add_test(NAME strata_bench_smoke_run
    COMMAND strata-bench --suite smoke --out ${_bench_test_dir}/all)
  add_test(NAME strata_bench_smoke_shard1
    COMMAND strata-bench --suite smoke --shard 1/2 --no-charts --out ${_bench_test_dir}/shard1)
  add_test(NAME strata_bench_smoke_shard2
    COMMAND strata-bench --suite smoke --shard 2/2 --no-charts --out ${_bench_test_dir}/shard2)
  add_test(NAME strata_bench_smoke_merge
    COMMAND strata-bench merge ${_bench_test_dir}/merged ${_bench_test_dir}/shard2 ${_bench_test_dir}/shard1)
  # Exact methods agree with the abuffer reference (and the single-threaded C++ with both) to
  # 2^-10, the bound docs/methods.md gives abuffer against float64; measured: 6e-8.
  add_test(NAME strata_bench_smoke_check
    COMMAND strata-bench check ${_bench_test_dir}/all --exact-max-abs 0.0009765625)
  add_test(NAME strata_bench_smoke_check_merged
    COMMAND strata-bench check ${_bench_test_dir}/merged --same-runs ${_bench_test_dir}/all)
  set_tests_properties(strata_bench_smoke_run strata_bench_smoke_shard1 strata_bench_smoke_shard2
    PROPERTIES FIXTURES_SETUP bench_smoke_runs TIMEOUT 300 RUN_SERIAL TRUE)
  set_tests_properties(strata_bench_smoke_merge PROPERTIES FIXTURES_REQUIRED bench_smoke_runs
    FIXTURES_SETUP bench_smoke_merged TIMEOUT 120)
  set_tests_properties(strata_bench_smoke_check PROPERTIES FIXTURES_REQUIRED bench_smoke_runs TIMEOUT 60)
  set_tests_properties(strata_bench_smoke_check_merged PROPERTIES FIXTURES_REQUIRED "bench_smoke_runs;bench_smoke_merged"
    TIMEOUT 60)
  # Frames through the API after the first rebuild and upload nothing (exit status 1 otherwise).
  add_test(NAME strata_bench_steady_state
    COMMAND strata-bench steady-state --frames 3 --width 160 --height 120)
  set_tests_properties(strata_bench_steady_state PROPERTIES TIMEOUT 120)
  # The anti-aliasing cost series end to end, small (docs/benchmark.md, "Anti-aliasing cost").
  add_test(NAME strata_bench_samples
    COMMAND strata-bench samples --rounds 2 --width 160 --height 120 --samples 1 2 4)
  set_tests_properties(strata_bench_samples PROPERTIES TIMEOUT 120)
  # The check must catch what it claims to: a results folder with a broken field fails it.
  add_test(NAME strata_bench_check_rejects_a_broken_file
    COMMAND ${CMAKE_COMMAND} -E env python3 -c
      "import json,sys,shutil,subprocess; d=sys.argv[1]; o=sys.argv[2]; shutil.rmtree(o, ignore_errors=True); shutil.copytree(d, o); j=json.load(open(o+'/results.json')); del j['runs'][0]['error']['ssim']; json.dump(j, open(o+'/results.json','w')); sys.exit(0 if subprocess.run([sys.argv[3], 'check', o]).returncode != 0 else 1)"
      ${_bench_test_dir}/all ${_bench_test_dir}/broken $<TARGET_FILE:strata-bench>)
  set_tests_properties(strata_bench_check_rejects_a_broken_file PROPERTIES FIXTURES_REQUIRED bench_smoke_runs TIMEOUT 60)
  # The command lines of both bench programs: --help, defaults, usage errors (exit 2).
  add_test(NAME strata_bench_command_lines
    COMMAND bash ${PROJECT_SOURCE_DIR}/tests/bench_cli_test.sh $<TARGET_FILE:strata-raster-bench> $<TARGET_FILE:strata-bench>)
  set_tests_properties(strata_bench_command_lines PROPERTIES TIMEOUT 120)
endif()
