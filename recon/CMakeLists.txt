# dome_recon: silhouettes, visual-hull carving (CPU and OpenGL), marching
# cubes with refinement, smoothing and decimation.
add_library(dome_recon
  src/silhouette.cpp
  src/silhouette_views.cpp
  src/voxel_grid.cpp
  src/carve.cpp
  src/marching_cubes.cpp
  src/mesh_ops.cpp
  src/carve_gl.cpp
)
target_include_directories(dome_recon PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(dome_recon PUBLIC dome_datasets OpenMP::OpenMP_CXX PRIVATE OpenGL::EGL OpenGL::OpenGL)

dome_add_stage_tool(recon tool/recon_tool.cpp)
