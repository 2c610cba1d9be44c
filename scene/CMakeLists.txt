target_sources(strata PRIVATE
  ${CMAKE_CURRENT_SOURCE_DIR}/scene_loader.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/default_scene.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/json_positions.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/mesh_import.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/primitives.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/validate.cpp
)
