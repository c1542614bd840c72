find_program(DOME_BTF_PYTHON NAMES python3 PATHS /usr/bin NO_DEFAULT_PATH)
if(NOT DOME_BTF_PYTHON)
  find_program(DOME_BTF_PYTHON NAMES python3)
endif()
dome_add_test_suite(dome_btf_tests
  SOURCES
    btf_file_test.cpp
    btf_tool_test.cpp
    codec_test.cpp
    completion_test.cpp
    hemisphere_test.cpp
    lpca_stream_test.cpp
    lpca_test.cpp
    masked_lpca_test.cpp
    rig_layout_test.cpp
    ubo2014_test.cpp
  LIBS dome_btf dome_btf_tool OpenMP::OpenMP_CXX)
target_compile_definitions(dome_btf_tests PRIVATE
  DOME_BTF_PYTHON="${DOME_BTF_PYTHON}"
  DOME_BTF_READ_SCRIPT="${CMAKE_CURRENT_SOURCE_DIR}/read_btf.py")

# Parameterisation: one file per concept.
dome_add_test_suite(dome_btf_param_tests
  SOURCES
    atlas_packing_test.cpp
    atlas_raster_test.cpp
    chart_flattening_test.cpp
    chart_segmentation_test.cpp
    map_distortion_test.cpp
    parameterisation_test.cpp
    texel_footprint_test.cpp
    texel_surface_test.cpp
  LIBS dome_btf OpenMP::OpenMP_CXX)

# BTF measurement from captures (uses the synthetic captures of eval/).
if(TARGET dome_eval)
  dome_add_test_suite(dome_btf_measurement_tests
    SOURCES measurement_test.cpp
    LIBS dome_btf dome_eval)
endif()

# The BTF as a render material: LPCA decode, sampling tables, chi-square of
# sample() against pdf() with the renderer's test helper (tests/render).
if(TARGET dome_render AND EXISTS ${CMAKE_SOURCE_DIR}/btf/src/btf_material.cpp)
  dome_add_test_suite(dome_btf_material_tests
    SOURCES
      btf_material_test.cpp
      light_sampling_test.cpp
      lpca_evaluator_test.cpp
      ${CMAKE_SOURCE_DIR}/tests/render/chi_square.cpp
    LIBS dome_btf dome_render OpenMP::OpenMP_CXX)
endif()
