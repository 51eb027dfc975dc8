add_library(tx_cli STATIC options.cpp xdmf.cpp figure.cpp cmd_inspect.cpp cmd_simulate.cpp cmd_convert.cpp source.cpp cmd_analyze.cpp plots.cpp cmd_plot.cpp lab_options.cpp cmd_lab.cpp lab_figures.cpp cmd_demo.cpp cmd_study.cpp scene_runs.cpp cmd_calibrate.cpp cmd_export.cpp)
target_include_directories(tx_cli PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(tx_cli PUBLIC tx::core tx::corrections tx::lab tx::sim tx::readers tx::exporters Boost::program_options
                      tx_gnuplot_iostream PRIVATE tx_warnings)
add_executable(triaxkit main.cpp)
target_link_libraries(triaxkit PRIVATE tx_cli tx_warnings)
target_compile_definitions(tx_cli PRIVATE TX_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
