target_sources(tx_sim PRIVATE
  ${CMAKE_CURRENT_SOURCE_DIR}/faceted/cst_element.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/faceted/sphere_triangle.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/faceted/faceted_mesh.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/faceted/membrane_faceted.cpp)
