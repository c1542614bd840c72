# Registers a GoogleTest executable's test suites with ctest, one ctest test
# per suite (`<prefix><Suite>`, run as --gtest_filter=<Suite>.*), instead of
# one per test case as gtest_discover_tests does.
#
# Why: every test process first loads this project's shared libraries and
# theirs (OpenImageIO alone brings in over 250), about 0.25 s in the dynamic
# loader before main() and more under AddressSanitizer. With ~400 test
# cases that start-up was a large part of CI's test time on 2 cores; per
# suite it is paid ~120 times. A failing case is still named in the output
# (--output-on-failure), and one case runs with
#   <binary> --gtest_filter=Suite.Case
#
# Run as a script after each build of the executable:
#   cmake -DTEST_EXECUTABLE=... -DTEST_FILE=... -DTEST_PREFIX=... -DTEST_LABELS=a,b
#         -DTEST_ENVIRONMENT=K=V -DTEST_COST=seconds -DTEST_WORKING_DIRECTORY=...
#         -P DomeGTestSuites.cmake
# It writes TEST_FILE, which the directory's include file reads at ctest time.

foreach(var TEST_EXECUTABLE TEST_FILE TEST_WORKING_DIRECTORY)
  if(NOT DEFINED ${var})
    message(FATAL_ERROR "DomeGTestSuites.cmake: ${var} is not set")
  endif()
endforeach()

execute_process(
  COMMAND "${TEST_EXECUTABLE}" --gtest_list_tests
  WORKING_DIRECTORY "${TEST_WORKING_DIRECTORY}"
  OUTPUT_VARIABLE listing
  ERROR_VARIABLE listing_errors
  RESULT_VARIABLE listing_result
  TIMEOUT 120)
if(NOT listing_result EQUAL 0)
  message(FATAL_ERROR "${TEST_EXECUTABLE} --gtest_list_tests failed (${listing_result}):\n${listing}${listing_errors}")
endif()

# Suite lines start in column 0 and end in '.', optionally followed by
# "  # TypeParam = ..." for typed suites; case lines are indented. Other
# lines (gtest_main's "Running main() from ...") are neither.
string(REPLACE ";" "\\;" listing "${listing}")
string(REPLACE "\n" ";" lines "${listing}")
set(suites "")
foreach(line IN LISTS lines)
  if(line MATCHES "^([A-Za-z_][A-Za-z0-9_/]*)\\.( .*)?$")
    list(APPEND suites "${CMAKE_MATCH_1}")
  endif()
endforeach()
list(REMOVE_DUPLICATES suites)
string(REPLACE "," ";" TEST_LABELS "${TEST_LABELS}")
if(NOT TEST_COST)
  set(TEST_COST 0)
endif()
if(NOT suites)
  message(FATAL_ERROR "${TEST_EXECUTABLE} lists no test suites")
endif()

set(script "# Written by DomeGTestSuites.cmake from ${TEST_EXECUTABLE} --gtest_list_tests\n")
foreach(suite IN LISTS suites)
  set(name "${TEST_PREFIX}${suite}")
  string(APPEND script
    "add_test([=[${name}]=] [=[${TEST_EXECUTABLE}]=] [=[--gtest_filter=${suite}.*]=])\n"
    "set_tests_properties([=[${name}]=] PROPERTIES WORKING_DIRECTORY [=[${TEST_WORKING_DIRECTORY}]=]"
    " LABELS [=[${TEST_LABELS}]=] ENVIRONMENT [=[${TEST_ENVIRONMENT}]=] COST ${TEST_COST})\n")
endforeach()
file(WRITE "${TEST_FILE}.tmp" "${script}")
file(RENAME "${TEST_FILE}.tmp" "${TEST_FILE}")
