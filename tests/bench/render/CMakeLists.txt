# Rays per second of the path tracer against raw Embree over the same rays.
add_executable(dome_render_bench integrator_bench.cpp)
target_link_libraries(dome_render_bench PRIVATE dome_render embree benchmark::benchmark)
target_compile_definitions(dome_render_bench PRIVATE
  DOME_TEST_BUNNY="/usr/share/glmark2/models/bunny.obj"
  DOME_TEST_HDR_DIR="/usr/share/blender/datafiles/studiolights/world")

# Relative MSE between EXRs, for cycles_compare.py.
add_executable(dome_render_compare compare_images.cpp)
target_link_libraries(dome_render_compare PRIVATE dome_datasets)
