# Lab corrections (owner: lab): literature formulas, Eq. 7 fit, separate sigma_ax / sigma_rad
# corrections, correction tables, lab data readers, lab-vs-DEM comparison.
target_sources(tx_corrections PRIVATE
  ${CMAKE_CURRENT_SOURCE_DIR}/formulas.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/eq7_fit.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/lab_corrections.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/lab_data.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/compare.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/lab_dem.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/correction_table.cpp)
