cmake_minimum_required(VERSION 3.20)
# C must be enabled: FindHDF5 test-compiles a C file.
project(triaxkit VERSION 0.1.0 LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "" FORCE)
endif()

option(TX_BUILD_TESTS "Build the GoogleTest suites" ON)
option(TX_BUILD_BENCH "Build the benchmarks in bench/" ON)
option(TX_WERROR "Treat warnings as errors" OFF)
option(TX_SANITIZE "Build with AddressSanitizer and UBSan" OFF)
option(TX_FUZZ "Build libFuzzer targets (needs clang)" OFF)

include(cmake/TxDeps.cmake)

add_library(tx_warnings INTERFACE)
target_compile_options(tx_warnings INTERFACE -Wall -Wextra $<$<BOOL:${TX_WERROR}>:-Werror>
  # GCC 12 reports false -Wrestrict positives inside std::string concatenation (GCC PR 105651).
  $<$<AND:$<CXX_COMPILER_ID:GNU>,$<VERSION_LESS:$<CXX_COMPILER_VERSION>,13>>:-Wno-restrict>)
if(TX_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer)
  add_link_options(-fsanitize=address,undefined)
endif()

add_subdirectory(core)
add_subdirectory(corrections)
add_subdirectory(lab)
add_subdirectory(sim)
add_subdirectory(readers)
add_subdirectory(exporters)
add_subdirectory(sample_data/generator)
add_subdirectory(cli)
if(TX_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(TX_BUILD_BENCH)
  add_subdirectory(bench)
endif()
