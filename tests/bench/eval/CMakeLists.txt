# Benchmarks of the evaluation metrics: point-to-mesh queries (Embree BVH
# against brute force) and the geometric error of the bunny.
add_executable(eval_metrics_bench eval_metrics_bench.cpp)
target_link_libraries(eval_metrics_bench PRIVATE dome_eval benchmark::benchmark assimp::assimp)
target_compile_definitions(eval_metrics_bench PRIVATE DOME_TEST_BUNNY="/usr/share/glmark2/models/bunny.obj")

# Synthetic capture speed against a raw Embree loop over the same rays.
add_executable(synth_bench synth_bench.cpp)
target_link_libraries(synth_bench PRIVATE dome_eval benchmark::benchmark embree OpenMP::OpenMP_CXX)
