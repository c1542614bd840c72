# Benchmarks of BTF evaluation and compression (scripts beside this file run
# the dome-btf bench subcommand: lpca_speed.py, completion_bench.py,
# rate_distortion.py).
add_executable(btf_eval_bench ${CMAKE_CURRENT_LIST_DIR}/btf_eval_benchmark.cpp ${CMAKE_CURRENT_LIST_DIR}/bench_queries.cpp)
target_link_libraries(btf_eval_bench PRIVATE dome_btf benchmark::benchmark)
if(TARGET dome_render AND EXISTS ${CMAKE_SOURCE_DIR}/btf/src/btf_material.cpp)
  # BtfMaterial (LPCA decode) against the renderer's GGX evaluation.
  target_link_libraries(btf_eval_bench PRIVATE dome_render)
  target_compile_definitions(btf_eval_bench PRIVATE DOME_BTF_BENCH_WITH_RENDER=1)
endif()
