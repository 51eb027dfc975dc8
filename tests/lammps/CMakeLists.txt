# Issue 21. Two executables:
# - tx_exporter_tests (label unit): the contact-law mapping and the refusals, no LAMMPS needed;
# - tx_lammps_tests (label lammps, not run by CI): decks run by the real `lmp` (and `mpirun -np 2`),
#   skipped when lmp is absent. `ctest --test-dir build -L lammps` (about 2-3 minutes).
tx_add_test_exe(tx_exporter_tests exporter_test.cpp)
target_link_libraries(tx_exporter_tests PRIVATE tx::exporters tx::sim tx::core HDF5::HDF5 GTest::gmock)
target_compile_definitions(tx_exporter_tests PRIVATE TX_CLI_BINARY="$<TARGET_FILE:triaxkit>")
add_dependencies(tx_exporter_tests triaxkit)
gtest_discover_tests(tx_exporter_tests PROPERTIES LABELS unit)

find_program(TX_LMP lmp)
find_program(TX_MPIRUN mpirun)
tx_add_test_exe(tx_lammps_tests lammps_run_test.cpp)
target_link_libraries(tx_lammps_tests PRIVATE tx::exporters tx::sim tx::core GTest::gmock)
target_compile_definitions(tx_lammps_tests PRIVATE TX_CLI_BINARY="$<TARGET_FILE:triaxkit>"
                           TX_LMP="${TX_LMP}" TX_MPIRUN="${TX_MPIRUN}")
add_dependencies(tx_lammps_tests triaxkit)
gtest_discover_tests(tx_lammps_tests PROPERTIES LABELS lammps TIMEOUT 300 SKIP_REGULAR_EXPRESSION "\\[  SKIPPED \\]")
