# Benchmarks: never part of ctest's unit label. One include per area.
foreach(area decomposition sim readers)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${area}.cmake)
    include(${CMAKE_CURRENT_SOURCE_DIR}/${area}.cmake)
  endif()
endforeach()
