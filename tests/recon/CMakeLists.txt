dome_add_test_suite(dome_recon_tests
  SOURCES
    accuracy_test.cpp
    carve_test.cpp
    carve_gl_test.cpp
    marching_cubes_test.cpp
    mesh_ops_test.cpp
    recon_tool_test.cpp
    silhouette_test.cpp
    silhouette_threshold_test.cpp
    holder_test.cpp
  LIBS dome_recon_tool embree)
