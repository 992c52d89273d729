# The table of docs/bad_inputs.md, row by row, as tests: each command, run from the source
# folder, must fail and print exactly its row's message (one line), within bounded memory
# (2 GiB of address space, outside the sanitizer builds) and a hang guard of 10 seconds.
if(NOT (DECPOMDP_BUILD_TOOLS AND DECPOMDP_BUILD_EXAMPLES))
  return()
endif()
find_program(_prlimit prlimit)
set(_limit "")
if(_prlimit AND NOT DECPOMDP_SANITIZE)  # the sanitizers reserve far more address space
  set(_limit ${_prlimit} --as=2147483648 --)
endif()

file(READ ${PROJECT_SOURCE_DIR}/docs/bad_inputs.md _text)
# CMake lists split at semicolons, except inside square brackets: hide all three.
string(REPLACE ";" "<semicolon>" _text "${_text}")
string(REPLACE "[" "<open>" _text "${_text}")
string(REPLACE "]" "<close>" _text "${_text}")
string(REPLACE "\n" ";" _lines "${_text}")
set(_count 0)
foreach(_line IN LISTS _lines)
  string(REPLACE "<open>" "[" _line "${_line}")
  string(REPLACE "<close>" "]" _line "${_line}")
  if(NOT _line MATCHES "^\\| ([0-9]+) \\| [^|]+ \\| `([^`]+)` \\| `([^`]+)` \\|$")
    continue()
  endif()
  set(_number ${CMAKE_MATCH_1})
  separate_arguments(_command UNIX_COMMAND "${CMAKE_MATCH_2}")
  set(_message "${CMAKE_MATCH_3}")
  list(POP_FRONT _command _program)
  if(_program STREQUAL "smorphi")
    set(_program $<TARGET_FILE:smorphi>)
  elseif(_program STREQUAL "dpomdp")
    set(_program $<TARGET_FILE:dpomdp>)
  else()
    message(FATAL_ERROR "docs/bad_inputs.md row ${_number}: unknown program ${_program}")
  endif()
  string(REGEX REPLACE "([][.*+?^$()|\\\\])" "\\\\\\1" _expect "${_message}")
  # A semicolon or a square bracket in an argument would split or join CMake's lists: any
  # character stands for them.
  string(REPLACE "<semicolon>" "." _expect "${_expect}")
  string(REPLACE "\\[" "." _expect "${_expect}")
  string(REPLACE "\\]" "." _expect "${_expect}")
  decpomdp_add_program_test(bad_input:${_number} EXPECT_FAILURE
    COMMAND ${_limit} ${_program} ${_command}
    EXPECT "^${_expect}\n$"
    WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
  set_tests_properties(bad_input:${_number} PROPERTIES TIMEOUT 10)
  math(EXPR _count "${_count} + 1")
endforeach()
if(_count LESS 40)
  message(FATAL_ERROR "docs/bad_inputs.md: ${_count} rows, expected at least 40")
endif()
