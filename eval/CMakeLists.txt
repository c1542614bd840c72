# dome_eval: evaluation against ground truth. This file lists the metrics
# sources (geometric and appearance error); the synthetic-capture and demo
# sources are appended to the same targets from their own lists below.
set(DOME_EVAL_METRICS_SOURCES
  src/ciede2000.cpp
  src/color_map.cpp
  src/error_coloring.cpp
  src/geometric_error.cpp
  src/image_error.cpp
  src/observability.cpp
  src/point_mesh_distance.cpp
  src/surface_sampling.cpp
  src/volume_iou.cpp
)
add_library(dome_eval ${DOME_EVAL_METRICS_SOURCES})
target_include_directories(dome_eval PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(dome_eval PUBLIC dome_datasets PRIVATE embree OpenMP::OpenMP_CXX)

# dome-eval and its subcommands: one source per subcommand (tool/*_command.cpp).
set(DOME_EVAL_METRICS_TOOL_SOURCES
  tool/eval_tool.cpp
  tool/geom_command.cpp
  tool/image_command.cpp
)
dome_add_stage_tool(eval ${DOME_EVAL_METRICS_TOOL_SOURCES})
target_link_libraries(dome_eval_tool PRIVATE OpenMP::OpenMP_CXX)

# Synthetic dome captures with ground truth (rendered with the render stage's engine).
set(DOME_EVAL_SYNTH_SOURCES
  src/ground_truth_material.cpp
  src/sensor_model.cpp
  src/capture_shading.cpp
  src/synthetic_capture.cpp
  src/pipeline_step.cpp
  src/report.cpp
  src/vertex_colors_material.cpp
)
target_sources(dome_eval PRIVATE ${DOME_EVAL_SYNTH_SOURCES})
target_link_libraries(dome_eval PUBLIC dome_render)

# Per-stage BTF error against the ground-truth BTF (reads the BTF stage's files and texel surface).
if(TARGET dome_btf)
  target_sources(dome_eval PRIVATE src/btf_error.cpp)
  target_link_libraries(dome_eval PUBLIC dome_btf)
  target_sources(dome_eval_tool PRIVATE tool/btf_command.cpp)
  target_compile_definitions(dome_eval_tool PRIVATE DOME_EVAL_HAVE_BTF)
endif()
target_compile_definitions(dome_eval PRIVATE DOME_EVAL_SCRIPTS_DIR="${CMAKE_CURRENT_SOURCE_DIR}/scripts")
target_sources(dome_eval_tool PRIVATE tool/synth_command.cpp tool/report_command.cpp tool/demo_command.cpp)
