# `dome`: one command that runs any stage's tool (`dome recon ...`) and the demo.
get_property(stages GLOBAL PROPERTY DOME_STAGE_TOOLS)
add_executable(dome main.cpp)
target_link_libraries(dome PRIVATE dome_cli)
foreach(stage ${stages})
  string(TOUPPER ${stage} upper)
  target_compile_definitions(dome PRIVATE DOME_HAVE_${upper}=1)
  target_link_libraries(dome PRIVATE dome_${stage}_tool)
endforeach()
