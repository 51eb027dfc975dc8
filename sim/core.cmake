# DEM driver core (owned by the sim area): contact law, grain system, scene, rigid cylinder,
# the driver and its stages (sim/driver/).
target_sources(tx_sim PRIVATE
  ${CMAKE_CURRENT_SOURCE_DIR}/dem_system.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/dem_system_forces.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/scene.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/scene_estimate.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/rigid_cylinder.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/lateral_boundaries.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/driver.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/run_estimate.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/driver/state.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/driver/simulation.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/driver/generation.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/driver/generation_control.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/driver/consolidation.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/driver/shear.cpp)
# sqrt without errno handling in the contact kernel, and FP operations taken as non-trapping
# so that the pair loop's law vectorises (selects, no branches); no other fast-math: the
# results stay IEEE, bit for bit those of the scalar loop
set_source_files_properties(${CMAKE_CURRENT_SOURCE_DIR}/dem_system.cpp ${CMAKE_CURRENT_SOURCE_DIR}/dem_system_forces.cpp
                            PROPERTIES COMPILE_OPTIONS "-fno-math-errno;-fno-trapping-math")
