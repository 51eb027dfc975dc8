# One test executable per area; labels: unit (CI), corpus (CI: the bad-input corpus), slow (not in CI), extreme (not in CI).
include(GoogleTest)
function(tx_add_test_exe name)
  add_executable(${name} ${ARGN})
  target_link_libraries(${name} PRIVATE GTest::gtest_main GTest::gtest tx_warnings)
  target_compile_definitions(${name} PRIVATE
    TX_SOURCE_DIR="${PROJECT_SOURCE_DIR}" TX_SHARED_DIR="${PROJECT_SOURCE_DIR}/../shared")
endfunction()
foreach(area core decomposition lab sim faceted bonded readers cli corpus)
  add_subdirectory(${area})
endforeach()
# The stiff/extreme suite (issue 10): minutes, label `extreme` (not run by CI).
add_test(NAME extreme_suite COMMAND ${PROJECT_SOURCE_DIR}/scripts/extreme_suite ${CMAKE_BINARY_DIR}
         ${CMAKE_BINARY_DIR}/extreme)
set_tests_properties(extreme_suite PROPERTIES LABELS extreme TIMEOUT 3600)
