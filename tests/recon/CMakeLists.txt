dome_add_test_suite(dome_recon_tests
  SOURCES
    carve_test.cpp
  LIBS dome_recon embree)
