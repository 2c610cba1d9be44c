target_sources(strata PRIVATE
  ${CMAKE_CURRENT_SOURCE_DIR}/runtime.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/pipeline.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/key_ids.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/renderer.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/device_scene.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/fragment_lists.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/methods/registry.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/methods/opaque.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/methods/abuffer.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/methods/peel.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/methods/dual_peel.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/methods/wboit.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/methods/mboit.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/methods/kbuffer.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/methods/stipple.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/methods/sorted.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/methods/bsp.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/options.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/planar_reflection.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/dynamic_cube_map.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/image_io.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/reference.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/bsp_tree.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/deep_image.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/environment_map.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/raytrace.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/scene_edit.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/texture.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/multisample.cpp
)
# The view-projection is part of the rasterization contract: no fused multiply-add.
set_source_files_properties(${CMAKE_CURRENT_SOURCE_DIR}/pipeline.cpp PROPERTIES COMPILE_OPTIONS -ffp-contract=off)
# So is each sample's offset view-projection.
set_source_files_properties(${CMAKE_CURRENT_SOURCE_DIR}/multisample.cpp PROPERTIES COMPILE_OPTIONS -ffp-contract=off)
# kernels/texture_sample.inc.cl gives the kernels' bits on the host only without fused multiply-add.
set_source_files_properties(${CMAKE_CURRENT_SOURCE_DIR}/texture.cpp PROPERTIES COMPILE_OPTIONS -ffp-contract=off)
