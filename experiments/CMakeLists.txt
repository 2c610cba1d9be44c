# Experiments: measurements that informed strata's design, kept runnable but outside the product
# (not installed, not in CTest). Enabled with -DSTRATA_BUILD_EXPERIMENTS=ON.
add_subdirectory(kernel_shapes)
