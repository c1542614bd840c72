# Benchmarks of BTF evaluation and compression (scripts beside this file run
# the dome-btf bench subcommand: lpca_speed.py, completion_bench.py,
# rate_distortion.py).
add_executable(btf_eval_bench ${CMAKE_CURRENT_LIST_DIR}/btf_eval_benchmark.cpp)
target_link_libraries(btf_eval_bench PRIVATE dome_btf benchmark::benchmark)
