# tx::corrections: the stress decomposition of DEM runs (decomposition.cmake). The lab
# corrections are their own library beside it (lab/, tx::lab).
add_library(tx_corrections)
add_library(tx::corrections ALIAS tx_corrections)
target_include_directories(tx_corrections PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(tx_corrections PUBLIC tx::core Eigen3::Eigen PRIVATE tx_warnings)
include(${CMAKE_CURRENT_SOURCE_DIR}/decomposition.cmake)
