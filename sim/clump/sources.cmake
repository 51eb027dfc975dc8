# Clumps (issue 18): mass properties of sphere unions, templates, rigid-body rotation
# (NO_SQUISH). The template generator's CGAL convex hull lives in polyhedron_hull.cpp only.
target_sources(tx_sim PRIVATE
  ${CMAKE_CURRENT_SOURCE_DIR}/clump/mass_properties.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/clump/clump_template.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/clump/rigid_body.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/clump/clump_bodies.cpp)
