# Benchmarks: each stage adds its own from tests/bench/<stage>/CMakeLists.txt.
foreach(s acquire recon render btf eval)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${s}/CMakeLists.txt)
    add_subdirectory(${s})
  endif()
endforeach()
