# Example programs using strata's public API only (include/strata/), linked like a user would
# link them: against strata::strata.
add_executable(strata-example-render render_scene.cpp)
target_compile_options(strata-example-render PRIVATE ${STRATA_WARNING_FLAGS})
target_link_libraries(strata-example-render PRIVATE strata::strata)

add_executable(strata-example-two-methods two_methods.cpp)
target_compile_options(strata-example-two-methods PRIVATE ${STRATA_WARNING_FLAGS})
target_link_libraries(strata-example-two-methods PRIVATE strata::strata)
