# cmake -DNM=<nm> -DLIBRARY=<libdecpomdp_networks.a> -DOBJECT=<an object of a program> -P networks_compiled_once.cmake
# With DECPOMDP_COMPILED_NETWORKS, the float networks are defined in decpomdp::networks and
# only referenced (undefined symbols) by a program's own files, which is the whole point.
cmake_policy(VERSION 3.20)

# Sets <out> to DEFINED, REFERENCED or ABSENT: how <file> holds a function named <symbol>.
function(symbol_kind file symbol out)
  execute_process(COMMAND ${NM} -C ${file} OUTPUT_VARIABLE _symbols RESULT_VARIABLE _rc)
  if(NOT _rc EQUAL 0)
    message(FATAL_ERROR "${NM} failed on ${file}")
  endif()
  set(_kind ABSENT)
  string(REGEX MATCHALL "\n[0-9a-f ]* [A-Za-z] [^\n]*${symbol}\\(" _lines "\n${_symbols}")
  foreach(_line IN LISTS _lines)
    if(_line MATCHES "^\n[0-9a-f]+ [TW] ")
      set(_kind DEFINED)
    elseif(_line MATCHES "^\n *U " AND NOT _kind STREQUAL "DEFINED")
      set(_kind REFERENCED)
    endif()
  endforeach()
  set(${out} ${_kind} PARENT_SCOPE)
endfunction()

foreach(_symbol "decpomdp::nn::make_mlp<float>" "decpomdp::nn::forward<float>" "decpomdp::nn::backward<float>"
                "decpomdp::nn::adam_step<float>")
  symbol_kind(${LIBRARY} ${_symbol} _in_library)
  symbol_kind(${OBJECT} ${_symbol} _in_object)
  if(NOT _in_library STREQUAL "DEFINED" OR NOT _in_object STREQUAL "REFERENCED")
    message(FATAL_ERROR "${_symbol}: ${_in_library} in ${LIBRARY}, ${_in_object} in ${OBJECT} (expected DEFINED and REFERENCED)")
  endif()
endforeach()
message(STATUS "the float networks are compiled once, in ${LIBRARY}")
