dome_add_test_suite(dome_datasets_tests
  SOURCES
    atomic_file_test.cpp
    camera_test.cpp
    capture_test.cpp
    dome_layout_test.cpp
    image_test.cpp
    json_file_test.cpp
    json_keys_test.cpp
    mesh_test.cpp
    mesh_check_test.cpp
    off_reader_test.cpp
    ply_reader_test.cpp
    random_test.cpp
    ground_truth_objects_test.cpp
    mesostructure_test.cpp
    ray_caster_test.cpp
  LIBS dome_datasets)
