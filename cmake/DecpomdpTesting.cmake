# Helpers that every test folder uses, so each folder's CMakeLists.txt stays a few lines.
include_guard(GLOBAL)

# decpomdp_add_tests(<name> SOURCES <files...> [LIBS <targets...>] [LABELS <labels...>] [HEADER_ONLY])
# One Catch2 executable from the shared main; each TEST_CASE becomes a ctest test.
# Label `slow` for tests that the sanitizer run skips. HEADER_ONLY: the library as its users
# get it, every network instantiated in the test's own files (not from decpomdp::networks).
function(decpomdp_add_tests name)
  cmake_parse_arguments(ARG "HEADER_ONLY" "" "SOURCES;LIBS;LABELS" ${ARGN})
  add_executable(${name} ${ARG_SOURCES})
  if(ARG_HEADER_ONLY)
    target_link_libraries(${name} PRIVATE decpomdp_program_flags)
    target_include_directories(${name} PRIVATE ${PROJECT_SOURCE_DIR}/tools)
  else()
    target_link_libraries(${name} PRIVATE decpomdp_program_options)
  endif()
  target_link_libraries(${name} PRIVATE decpomdp_catch_main decpomdp::decpomdp ${ARG_LIBS})
  target_compile_definitions(${name} PRIVATE
    DECPOMDP_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
    DECPOMDP_SHARED_DATA_DIR="${DECPOMDP_SHARED_DATA_DIR}")
  set(_properties "")
  if(ARG_LABELS)
    set(_properties PROPERTIES LABELS "${ARG_LABELS}")
  endif()
  catch_discover_tests(${name} TEST_PREFIX "${name}:" DISCOVERY_MODE PRE_TEST ${_properties})
endfunction()

# decpomdp_add_compile_fail_test(<name> SOURCE <file> EXPECT <regex> [LIBS <targets...>])
# The source must NOT compile, and the compiler's message must match EXPECT: this pins down
# the readable diagnostics of the concepts.
function(decpomdp_add_compile_fail_test name)
  cmake_parse_arguments(ARG "" "SOURCE;EXPECT" "LIBS" ${ARGN})
  add_executable(${name} EXCLUDE_FROM_ALL ${ARG_SOURCE})
  target_link_libraries(${name} PRIVATE decpomdp::decpomdp ${ARG_LIBS})
  add_test(NAME compile_fail:${name}
    COMMAND ${CMAKE_COMMAND} --build ${PROJECT_BINARY_DIR} --target ${name})
  set_tests_properties(compile_fail:${name} PROPERTIES
    PASS_REGULAR_EXPRESSION "${ARG_EXPECT}"
    RESOURCE_LOCK build_tree)
endfunction()

# decpomdp_add_program_test(<name> COMMAND <program> <args...> [EXPECT <regex>] [EXPECT_FAILURE] [LABELS ...])
# Runs a program; it must exit 0 (with EXPECT_FAILURE: non-zero) and, with EXPECT, print
# something matching it.
function(decpomdp_add_program_test name)
  cmake_parse_arguments(ARG "EXPECT_FAILURE" "EXPECT;WORKING_DIRECTORY" "COMMAND;LABELS" ${ARGN})
  if(NOT ARG_WORKING_DIRECTORY)
    set(ARG_WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR})
  endif()
  add_test(NAME ${name}
    COMMAND ${CMAKE_COMMAND} "-DEXPECT=${ARG_EXPECT}" "-DEXPECT_FAILURE=${ARG_EXPECT_FAILURE}"
      -P ${PROJECT_SOURCE_DIR}/cmake/RunAndMatch.cmake ${ARG_COMMAND}
    WORKING_DIRECTORY ${ARG_WORKING_DIRECTORY})
  if(ARG_LABELS)
    set_tests_properties(${name} PROPERTIES LABELS "${ARG_LABELS}")
  endif()
endfunction()
