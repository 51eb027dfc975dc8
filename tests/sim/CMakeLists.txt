# tests for sim (owned by its area)
tx_add_test_exe(tx_sim_tests
  hertz_mindlin_test.cpp dem_system_test.cpp scene_test.cpp scene_estimate_test.cpp rigid_cylinder_test.cpp driver_test.cpp
  lateral_boundaries_test.cpp contact_law_golden_test.cpp generation_control_test.cpp)
target_link_libraries(tx_sim_tests PRIVATE tx::sim tx::core GTest::gmock)
gtest_discover_tests(tx_sim_tests PROPERTIES LABELS unit)

# a command-line runner of run_simulation for the slow tests (SIGKILL + --resume)
add_executable(tx_sim_run sim_runner.cpp)
target_link_libraries(tx_sim_run PRIVATE tx::sim tx::core tx_warnings)

tx_add_test_exe(tx_sim_slow_tests sim_slow_test.cpp)
target_link_libraries(tx_sim_slow_tests PRIVATE tx::sim tx::core GTest::gmock)
target_compile_definitions(tx_sim_slow_tests PRIVATE TX_SIM_RUNNER="$<TARGET_FILE:tx_sim_run>")
add_dependencies(tx_sim_slow_tests tx_sim_run)
gtest_discover_tests(tx_sim_slow_tests PROPERTIES LABELS slow DISCOVERY_TIMEOUT 30)

# clumps (issue 18): mass properties, rigid-body rotation, template library
tx_add_test_exe(tx_clump_tests clump_mass_test.cpp clump_rotation_test.cpp clump_template_test.cpp
  clump_platen_test.cpp)
target_link_libraries(tx_clump_tests PRIVATE tx::sim tx::core GTest::gmock)
gtest_discover_tests(tx_clump_tests PROPERTIES LABELS unit)
