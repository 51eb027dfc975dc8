# Love-Weber stress decomposition (paper Eqs. 2-6), sample geometry and per-run analysis.
# geometry.cpp and mesh_volume.cpp are the only translation units that include CGAL.
target_sources(tx_corrections PRIVATE
  ${CMAKE_CURRENT_SOURCE_DIR}/love_weber.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/geometry.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/mesh_volume.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/decomp_frame.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/analysis.cpp)
target_link_libraries(tx_corrections PRIVATE CGAL::CGAL)
