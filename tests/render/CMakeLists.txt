dome_add_test_suite(dome_render_tests
  SOURCES
    chi_square.cpp
    environment_test.cpp
    film_test.cpp
    render_tool_test.cpp
    integrator_test.cpp
    materials_test.cpp
    sampling_test.cpp
    scene_test.cpp
  LIBS dome_render dome_render_tool dome_datasets OpenMP::OpenMP_CXX)
