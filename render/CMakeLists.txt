# dome_render: the Embree path tracer (materials, environments, scenes, film).
add_library(dome_render
  src/environment.cpp
  src/film.cpp
  src/frame.cpp
  src/integrator.cpp
  src/materials.cpp
  src/microfacet.cpp
  src/sampler.cpp
  src/sampling.cpp
  src/scene.cpp
  src/scene_file.cpp
  src/svbrdf.cpp
)
target_include_directories(dome_render PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(dome_render PUBLIC dome_datasets Eigen3::Eigen nlohmann_json::nlohmann_json
  PRIVATE embree OpenMP::OpenMP_CXX)

dome_add_stage_tool(render tool/render_tool.cpp)
# The tool also knows the materials other stages define (they build on dome_render).
if("btf" IN_LIST DOME_STAGES)
  target_link_libraries(dome_render_tool PRIVATE dome_btf)
  target_compile_definitions(dome_render_tool PRIVATE DOME_RENDER_WITH_BTF=1)
endif()
if("eval" IN_LIST DOME_STAGES)
  target_link_libraries(dome_render_tool PRIVATE dome_eval)
  target_compile_definitions(dome_render_tool PRIVATE DOME_RENDER_WITH_GROUND_TRUTH=1)
endif()
