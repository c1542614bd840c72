# dome_recon: silhouettes, visual-hull carving (CPU and OpenGL), marching
# cubes with refinement, smoothing and decimation.
add_library(dome_recon
  src/silhouette.cpp
  src/silhouette_capture.cpp
  src/silhouette_threshold.cpp
  src/light_stack.cpp
  src/holder_plane.cpp
  src/mask_ops.cpp
  src/silhouette_views.cpp
  src/voxel_grid.cpp
  src/carve.cpp
  src/marching_cubes.cpp
  src/marching_cubes_table.cpp
  src/edge_exit.cpp
  src/surface_refinement.cpp
  src/mesh_ops.cpp
  src/carve_gl.cpp
)
target_include_directories(dome_recon PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
# The hull is defined by the exact IEEE evaluation of the projection: no
# fused multiply-adds (-march=native would otherwise allow them), so that
# every carver and the GL shader (`precise`) agree bit for bit.
target_compile_options(dome_recon PUBLIC $<$<CXX_COMPILER_ID:GNU,Clang>:-ffp-contract=off>)
# Lets the compiler if-convert the comparisons in the batched point tests
# (vectorisation); it changes no value, only what may be assumed of FP traps.
set_source_files_properties(src/silhouette_views.cpp src/marching_cubes.cpp src/edge_exit.cpp PROPERTIES COMPILE_OPTIONS
  $<$<CXX_COMPILER_ID:GNU,Clang>:-fno-trapping-math>)
target_link_libraries(dome_recon PUBLIC dome_datasets OpenMP::OpenMP_CXX PRIVATE OpenGL::EGL OpenGL::OpenGL)

dome_add_stage_tool(recon tool/recon_tool.cpp)
