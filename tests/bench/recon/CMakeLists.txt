# Recon benchmarks (run by hand; see recon/README.md).
if(TARGET dome_recon)
  add_executable(dome_recon_bench recon_bench.cpp)
  target_include_directories(dome_recon_bench PRIVATE ${CMAKE_SOURCE_DIR}/tests/bench)
  target_link_libraries(dome_recon_bench PRIVATE dome_recon benchmark::benchmark)

  add_executable(dome_recon_carve_timing carve_timing.cpp)
  target_include_directories(dome_recon_carve_timing PRIVATE ${CMAKE_SOURCE_DIR}/tests/bench)
  target_link_libraries(dome_recon_carve_timing PRIVATE dome_recon)

  add_executable(dome_recon_mc_timing mc_timing.cpp)
  target_include_directories(dome_recon_mc_timing PRIVATE ${CMAKE_SOURCE_DIR}/tests/bench)
  target_link_libraries(dome_recon_mc_timing PRIVATE dome_recon)
endif()
