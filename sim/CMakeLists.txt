# tx::sim: DEM driver core (core.cmake), faceted membrane (faceted/sources.cmake),
# bonded-sphere membrane (bonded/sources.cmake), clumps (clump/sources.cmake).
add_library(tx_sim)
add_library(tx::sim ALIAS tx_sim)
target_include_directories(tx_sim PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(tx_sim PUBLIC tx::core Eigen3::Eigen PRIVATE tx_warnings tomlplusplus::tomlplusplus)
if(OpenMP_CXX_FOUND)
  target_link_libraries(tx_sim PUBLIC OpenMP::OpenMP_CXX)
endif()
include(${CMAKE_CURRENT_SOURCE_DIR}/core.cmake)
include(${CMAKE_CURRENT_SOURCE_DIR}/faceted/sources.cmake)
include(${CMAKE_CURRENT_SOURCE_DIR}/bonded/sources.cmake)
include(${CMAKE_CURRENT_SOURCE_DIR}/clump/sources.cmake)
