# dome_btf: the BTF data type and file format, hemisphere interpolation and
# evaluation, local PCA compression, completion, baseline codecs, UBO2014 I/O.
find_package(ZLIB REQUIRED)
add_library(dome_btf
  src/analytic_brdf.cpp
  src/btf.cpp
  src/btf_archive.cpp
  src/btf_eval.cpp
  src/btf_file.cpp
  src/codec.cpp
  src/codec_analytic.cpp
  src/completion.cpp
  src/completion_benchmark.cpp
  src/hemisphere.cpp
  src/linalg.cpp
  src/lpca.cpp
  src/lpca_evaluator.cpp
  src/lpca_decode.cpp
  src/lpca_decode_fused.cpp
  src/lpca_stream.cpp
  src/masked_lpca.cpp
  src/rig_layout.cpp
  src/synthetic.cpp
  src/ubo2014.cpp
)
# The one-pass decode's values must not depend on how the compiler pairs up
# its scalar arithmetic (the pair decode of LpcaEvaluator::evaluatePair
# equals two single decodes bit for bit): no contraction into FMAs but the
# written ones, and so compiled on its own, outside the unity batches.
set_source_files_properties(src/lpca_decode_fused.cpp PROPERTIES
  COMPILE_OPTIONS -ffp-contract=off SKIP_UNITY_BUILD_INCLUSION ON)
target_include_directories(dome_btf PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(dome_btf
  PUBLIC dome_datasets Eigen3::Eigen Imath::Imath nlohmann_json::nlohmann_json
  PRIVATE OpenMP::OpenMP_CXX Ceres::ceres ZLIB::ZLIB)

if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/tool/fit_command.cpp AND EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/src/texel_surface.cpp)
  dome_add_stage_tool(btf tool/btf_tool.cpp tool/fit_command.cpp tool/complete_command.cpp)
  target_compile_definitions(dome_btf_tool PRIVATE DOME_BTF_HAVE_FIT)
else()
  dome_add_stage_tool(btf tool/btf_tool.cpp tool/complete_command.cpp)
endif()
target_link_libraries(dome_btf_tool PRIVATE OpenMP::OpenMP_CXX)

# Parts written in parallel join the library once their sources are in the
# tree (the measurement needs the parameterisation's texel surface).
if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/src/texel_surface.cpp)
  # BTF measurement from a capture and its hull (resampling with visibility).
  target_sources(dome_btf PRIVATE src/measurement.cpp)

  # Texture-atlas parameterisation (charts, LSCM + ARAP, packing, texel surface).
  set(DOME_BTF_PARAM_SOURCES
    src/atlas_packing.cpp
    src/atlas_raster_packing.cpp
    src/chart_flattening.cpp
    src/chart_segmentation.cpp
    src/map_distortion.cpp
    src/parameterisation.cpp
    src/texel_footprint.cpp
    src/texel_surface.cpp
  )
  target_sources(dome_btf PRIVATE ${DOME_BTF_PARAM_SOURCES})
endif()
if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/src/btf_material.cpp AND TARGET dome_render)
  # The BTF as a material of the renderer.
  target_sources(dome_btf PRIVATE src/btf_material.cpp)
  # Light-direction sampling tables from the data (uses render's distributions).
  target_sources(dome_btf PRIVATE src/light_sampling.cpp)
  target_link_libraries(dome_btf PUBLIC dome_render)
endif()
