# One test executable per area; labels: unit (CI), corpus (CI: the bad-input corpus), slow (not in CI), extreme (not in CI).
include(GoogleTest)
function(tx_add_test_exe name)
  add_executable(${name} ${ARGN})
  target_link_libraries(${name} PRIVATE GTest::gtest_main GTest::gtest tx_warnings)
  target_compile_definitions(${name} PRIVATE
    TX_SOURCE_DIR="${PROJECT_SOURCE_DIR}" TX_SHARED_DIR="${PROJECT_SOURCE_DIR}/../shared")
endfunction()
foreach(area core decomposition lab sim faceted bonded readers cli layers corpus lammps size)
  add_subdirectory(${area})
endforeach()
# The stiff/extreme suite (issue 10): minutes, label `extreme` (not run by CI).
add_test(NAME extreme_suite COMMAND ${PROJECT_SOURCE_DIR}/scripts/extreme_suite ${CMAKE_BINARY_DIR}
         ${CMAKE_BINARY_DIR}/extreme)
set_tests_properties(extreme_suite PROPERTIES LABELS extreme TIMEOUT 3600)
# Issue 15: the numpy oracle of the re-analysis (tests/oracle/reanalysis_oracle.py) checks
# triaxkit analyze against Love-Weber sums and volumes computed from the raw files of every
# shared reference run. It needs a python3 with numpy (Debian: python3-numpy; on this project's
# machines the python3 first on PATH may be another one): skipped (exit 77) without it.
set(TX_ORACLE_PYTHON "")
foreach(py /usr/bin/python3 python3)
  find_program(_tx_py NAMES ${py} NO_CACHE)
  if(_tx_py AND NOT TX_ORACLE_PYTHON)
    execute_process(COMMAND ${_tx_py} -c "import numpy" RESULT_VARIABLE _tx_np OUTPUT_QUIET ERROR_QUIET)
    if(_tx_np EQUAL 0)
      set(TX_ORACLE_PYTHON ${_tx_py})
    endif()
  endif()
  unset(_tx_py)
endforeach()
if(TX_ORACLE_PYTHON)
  add_test(NAME reanalysis_oracle
           COMMAND ${TX_ORACLE_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/oracle/reanalysis_oracle.py $<TARGET_FILE:triaxkit>
                   ${PROJECT_SOURCE_DIR}/../shared ${CMAKE_BINARY_DIR}/oracle)
else()
  add_test(NAME reanalysis_oracle COMMAND ${CMAKE_COMMAND} -E echo "SKIP: no python3 with numpy (python3-numpy)")
  set_tests_properties(reanalysis_oracle PROPERTIES DISABLED TRUE)
endif()
set_tests_properties(reanalysis_oracle PROPERTIES LABELS unit SKIP_RETURN_CODE 77 TIMEOUT 600)
