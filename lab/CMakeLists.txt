# tx::lab: the lab corrections (owner: lab): literature formulas, the Eq. 7 fit, separate
# sigma_ax / sigma_rad corrections, correction tables, lab data readers (CSV with a column
# mapping, GDSLAB), lab-vs-DEM comparison. Beside tx::corrections (the stress decomposition of
# DEM runs): it sees core only, and reads its text through core's line reader and tokenizer.
add_library(tx_lab
  formulas.cpp
  eq7_fit.cpp
  lab_corrections.cpp
  lab_data.cpp
  compare.cpp
  lab_dem.cpp
  correction_table.cpp)
add_library(tx::lab ALIAS tx_lab)
target_include_directories(tx_lab PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(tx_lab PUBLIC tx::core Eigen3::Eigen PRIVATE tx_warnings)
