# libFuzzer targets for the text readers (configure with clang and -DTX_FUZZ=ON):
#   CC=clang CXX=clang++ cmake -S . -B build-fuzz -G Ninja -DTX_FUZZ=ON -DTX_BUILD_TESTS=OFF -DTX_BUILD_BENCH=OFF
#   cmake --build build-fuzz --target fuzz_lammps_dump fuzz_yade_csv fuzz_generic_csv
#   nice -n 15 build-fuzz/fuzz/fuzz_lammps_dump -max_total_time=180 fuzz/corpus/lammps_dump
if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
  message(FATAL_ERROR "TX_FUZZ needs clang (libFuzzer): configure with CXX=clang++")
endif()
# Instrument the reader library for coverage and ASan; the harness links libFuzzer's main.
target_compile_options(tx_readers PRIVATE -fsanitize=fuzzer-no-link,address -fno-omit-frame-pointer)
foreach(t fuzz_lammps_dump fuzz_yade_csv fuzz_generic_csv)
  add_executable(${t} ${t}.cpp)
  target_compile_options(${t} PRIVATE -fsanitize=fuzzer,address -fno-omit-frame-pointer)
  target_link_options(${t} PRIVATE -fsanitize=fuzzer,address)
  target_link_libraries(${t} PRIVATE tx::readers tx::core tx_warnings)
endforeach()
