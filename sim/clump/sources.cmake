# Clumps (issue 18): mass properties of sphere unions, templates, rigid-body rotation
# (NO_SQUISH), the seam to the pair loop, shape templates and their library file.
target_sources(tx_sim PRIVATE
  ${CMAKE_CURRENT_SOURCE_DIR}/clump/mass_properties.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/clump/clump_template.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/clump/rigid_body.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/clump/clump_bodies.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/clump/shape_generator.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/clump/clump_library.cpp)
# The convex hull is the only clump unit that includes CGAL; its own target keeps CGAL's
# -frounding-math away from the rest of tx_sim (the pair loop's codegen).
add_library(tx_clump_hull STATIC ${CMAKE_CURRENT_SOURCE_DIR}/clump/polyhedron_hull.cpp)
target_include_directories(tx_clump_hull PRIVATE ${PROJECT_SOURCE_DIR})
target_link_libraries(tx_clump_hull PRIVATE tx::core Eigen3::Eigen CGAL::CGAL tx_warnings)
target_link_libraries(tx_sim PRIVATE tx_clump_hull)
# writes sample_data/clumps/templates.toml (docs/clumps.md)
add_executable(tx_clump_library ${CMAKE_CURRENT_SOURCE_DIR}/clump/make_library.cpp)
target_link_libraries(tx_clump_library PRIVATE tx::sim tx::core tx_warnings)
