# Benchmarks: each stage adds its own from tests/bench/<stage>/CMakeLists.txt.
foreach(s ${DOME_STAGES})
  if(TARGET dome_${s} AND EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${s}/CMakeLists.txt)
    add_subdirectory(${s})
  endif()
endforeach()
