# dome_cli: conventions every tool follows (options, errors, exit codes).
add_library(dome_cli src/tool.cpp)
target_include_directories(dome_cli PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include ${CMAKE_BINARY_DIR}/generated)
target_link_libraries(dome_cli PUBLIC CLI11::CLI11 dome_datasets PRIVATE OpenMP::OpenMP_CXX)

# dome_add_stage_tool(<stage> <source...>): the stage's command library
# (a function run<Stage>Tool(argc, argv), used by the `dome` dispatcher) and
# its thin executable dome-<stage>.
function(dome_add_stage_tool stage)
  add_library(dome_${stage}_tool ${ARGN})
  target_link_libraries(dome_${stage}_tool PUBLIC dome_${stage} dome_cli)
  target_include_directories(dome_${stage}_tool PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/tool)
  set(main ${CMAKE_BINARY_DIR}/generated/tool_main_${stage}.cpp)
  string(SUBSTRING ${stage} 0 1 first)
  string(TOUPPER ${first} first)
  string(SUBSTRING ${stage} 1 -1 rest)
  set(function run${first}${rest}Tool)
  file(WRITE ${main}.in "// Generated: the thin dome-${stage} executable.\nint ${function}(int argc, char** argv);\nint main(int argc, char** argv) { return ${function}(argc, argv); }\n")
  configure_file(${main}.in ${main} COPYONLY)
  add_executable(dome-${stage} ${main})
  target_link_libraries(dome-${stage} PRIVATE dome_${stage}_tool)
  set_property(GLOBAL APPEND PROPERTY DOME_STAGE_TOOLS ${stage})
endfunction()
