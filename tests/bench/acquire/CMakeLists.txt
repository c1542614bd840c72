# Correction throughput on 3-megapixel JPEGs against the dome's 9.5 images/s.
add_executable(dome_acquire_bench correction_bench.cpp)
target_link_libraries(dome_acquire_bench PRIVATE dome_acquire benchmark::benchmark)
