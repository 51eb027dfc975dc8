add_executable(triaxkit main.cpp)
target_link_libraries(triaxkit PRIVATE tx::core tx::corrections tx::sim tx::readers Boost::program_options tx_gnuplot_iostream tx_warnings)
