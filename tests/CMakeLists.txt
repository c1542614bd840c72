# One GoogleTest executable per stage, a source file per concept; each test
# suite is one ctest test (cmake/DomeGTestSuites.cmake says why), named
# <executable>/<Suite>.

# dome_add_test_suite(<name> SOURCES ... LIBS ... [LABELS ...] [SECONDS n])
# Label a suite `no-sanitizer` to keep it out of CI's ASan/UBSan pass (say why).
# SECONDS: about how long its suites run; ctest starts the longest first, so
# that a minute-long end-to-end run does not start last and run alone (a
# fresh build has no timings of its own yet).
function(dome_add_test_suite name)
  cmake_parse_arguments(ARG "" "SECONDS" "SOURCES;LIBS;LABELS" ${ARGN})
  add_executable(${name} ${ARG_SOURCES})
  target_link_libraries(${name} PRIVATE ${ARG_LIBS} GTest::gtest GTest::gmock GTest::gtest_main)
  target_include_directories(${name} PRIVATE ${CMAKE_SOURCE_DIR}/tests)
  target_compile_definitions(${name} PRIVATE
    DOME_TEST_BUNNY="/usr/share/glmark2/models/bunny.obj"
    DOME_TEST_HDR_DIR="/usr/share/blender/datafiles/studiolights/world"
    DOME_BINARY_DIR="${CMAKE_BINARY_DIR}"
    DOME_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
  set(labels ${ARG_LABELS})
  if(NOT labels)
    set(labels unit)
  endif()
  # After each build the suites are listed into a file that ctest includes
  # (labels comma-separated on the command line).
  string(REPLACE ";" "," labels "${labels}")
  set(suites_file ${CMAKE_CURRENT_BINARY_DIR}/${name}_suites.cmake)
  add_custom_command(TARGET ${name} POST_BUILD
    COMMAND ${CMAKE_COMMAND} -DTEST_EXECUTABLE=$<TARGET_FILE:${name}> -DTEST_FILE=${suites_file}
            -DTEST_PREFIX=${name}/ "-DTEST_LABELS=${labels}" -DTEST_ENVIRONMENT=OMP_NUM_THREADS=2 "-DTEST_COST=${ARG_SECONDS}"
            -DTEST_WORKING_DIRECTORY=${CMAKE_CURRENT_BINARY_DIR} -P ${CMAKE_SOURCE_DIR}/cmake/DomeGTestSuites.cmake
    VERBATIM)
  set(include_file ${CMAKE_CURRENT_BINARY_DIR}/${name}_include.cmake)
  file(WRITE ${include_file}
    "if(EXISTS [=[${suites_file}]=])\n  include([=[${suites_file}]=])\nelse()\n"
    "  add_test([=[${name}_NOT_BUILT]=] [=[${name}_NOT_BUILT]=])\nendif()\n")
  set_property(DIRECTORY APPEND PROPERTY TEST_INCLUDE_FILES ${include_file})
endfunction()

add_subdirectory(datasets)
foreach(stage ${DOME_STAGES})
  if(TARGET dome_${stage} AND EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${stage}/CMakeLists.txt)
    add_subdirectory(${stage})
  endif()
endforeach()
if(DOME_BUILD_BENCHMARKS AND EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/bench/CMakeLists.txt)
  add_subdirectory(bench)
endif()
