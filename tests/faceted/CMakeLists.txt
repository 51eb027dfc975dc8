# tests for faceted (owned by its area)
tx_add_test_exe(tx_faceted_tests
  cst_element_test.cpp
  sphere_triangle_test.cpp
  membrane_faceted_test.cpp
  membrane_stability_test.cpp)
target_link_libraries(tx_faceted_tests PRIVATE tx::sim)
gtest_discover_tests(tx_faceted_tests PROPERTIES LABELS unit)

# the tiny faceted scene through the DEM driver (about 20 s): not in CI
tx_add_test_exe(tx_faceted_slow_tests faceted_scene_test.cpp)
target_link_libraries(tx_faceted_slow_tests PRIVATE tx::sim tx::core)
gtest_discover_tests(tx_faceted_slow_tests PROPERTIES LABELS slow)
