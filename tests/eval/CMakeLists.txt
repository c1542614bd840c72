dome_add_test_suite(dome_eval_tests
  SOURCES
    ciede2000_test.cpp
    color_map_test.cpp
    eval_tool_test.cpp
    geometric_error_test.cpp
    image_error_test.cpp
    observability_test.cpp
    point_mesh_distance_test.cpp
    report_test.cpp
    surface_sampling_test.cpp
    vertex_colors_material_test.cpp
    volume_iou_test.cpp
  LIBS dome_eval OpenMP::OpenMP_CXX)
# The tool tests run the dome-eval executable.
add_dependencies(dome_eval_tests dome-eval)
target_compile_definitions(dome_eval_tests PRIVATE DOME_EVAL_TOOL="$<TARGET_FILE:dome-eval>")

# Synthetic captures with ground truth.
dome_add_test_suite(dome_synth_tests
  SOURCES
    sensor_model_test.cpp
    synthetic_capture_test.cpp
  LIBS dome_eval OpenMP::OpenMP_CXX)

# The demo's pipeline end to end (every stage as a process). Kept out of the
# sanitizer pass: its stages' code is covered there by their own unit tests,
# and under ASan the run would take many minutes.
if(TARGET dome)
  dome_add_test_suite(dome_demo_tests SOURCES demo_test.cpp LIBS nlohmann_json::nlohmann_json LABELS no-sanitizer SECONDS 50)
  add_dependencies(dome_demo_tests dome)
  target_compile_definitions(dome_demo_tests PRIVATE DOME_DEMO_EXE="$<TARGET_FILE:dome>")
endif()

# The issue's end-to-end check of BTF measurement: the Lambert sphere from
# capture to a novel-view, novel-light render (every stage as a process, ~1
# minute on 2 cores; out of the sanitizer pass for the same reason as the demo).
if(TARGET dome)
  dome_add_test_suite(dome_end_to_end_tests SOURCES sphere_end_to_end_test.cpp
    LIBS dome_render dome_datasets nlohmann_json::nlohmann_json LABELS no-sanitizer SECONDS 75)
  add_dependencies(dome_end_to_end_tests dome)
  target_compile_definitions(dome_end_to_end_tests PRIVATE DOME_EXE="$<TARGET_FILE:dome>")
endif()

# Per-stage BTF error against the ground-truth BTF.
if(TARGET dome_btf)
  dome_add_test_suite(dome_eval_btf_tests SOURCES btf_error_test.cpp LIBS dome_eval dome_btf)
  add_dependencies(dome_eval_btf_tests dome-eval)
  target_compile_definitions(dome_eval_btf_tests PRIVATE DOME_EVAL_TOOL="$<TARGET_FILE:dome-eval>")
endif()
