# One GoogleTest executable per stage, a source file per concept; each test
# case is registered with ctest on its own.
include(GoogleTest)

# dome_add_test_suite(<name> SOURCES ... LIBS ... [LABELS ...])
# Label a suite `no-sanitizer` to keep it out of CI's ASan/UBSan pass (say why).
function(dome_add_test_suite name)
  cmake_parse_arguments(ARG "" "" "SOURCES;LIBS;LABELS" ${ARGN})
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
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 120 PROPERTIES ENVIRONMENT "OMP_NUM_THREADS=2" LABELS "${labels}")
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
