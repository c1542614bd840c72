# Benchmarks of the btf stage.
# Parameterisation of the glmark2 bunny (0.1 m) at 0.5 mm texels.
add_executable(btf_parameterisation_bench parameterisation_benchmark.cpp)
target_link_libraries(btf_parameterisation_bench PRIVATE dome_btf benchmark::benchmark)
target_compile_definitions(btf_parameterisation_bench PRIVATE DOME_TEST_BUNNY="/usr/share/glmark2/models/bunny.obj")
include(${CMAKE_CURRENT_SOURCE_DIR}/btf_codec_bench.cmake)
