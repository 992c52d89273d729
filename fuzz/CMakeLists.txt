# libFuzzer harnesses of every reader of outside input (Clang only: -DDECPOMDP_BUILD_FUZZERS=ON
# with CMAKE_CXX_COMPILER=clang++-14). Each is a test that fuzzes for DECPOMDP_FUZZ_SECONDS
# from the seed corpus in corpus/<name>/ (new inputs go to the build folder) and fails on
# any finding: a crash, a sanitizer report, a leak, more than 2 GiB of memory or an input
# that takes more than 10 seconds.
if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
  message(FATAL_ERROR "DECPOMDP_BUILD_FUZZERS needs Clang (libFuzzer), not ${CMAKE_CXX_COMPILER_ID}")
endif()
set(DECPOMDP_FUZZ_SECONDS 20 CACHE STRING "How long each fuzzing test runs")
foreach(_name dpomdp map trace archive config shapes)
  add_executable(fuzz_${_name} fuzz_${_name}.cpp)
  target_link_libraries(fuzz_${_name} PRIVATE decpomdp::smorphi)
  target_compile_options(fuzz_${_name} PRIVATE -g -O1 -fsanitize=fuzzer,address,undefined -fno-sanitize-recover=all)
  target_link_options(fuzz_${_name} PRIVATE -fsanitize=fuzzer,address,undefined)
  set(_found ${CMAKE_CURRENT_BINARY_DIR}/found/${_name})
  file(MAKE_DIRECTORY ${_found})
  add_test(NAME fuzz:${_name}
    COMMAND fuzz_${_name} -max_total_time=${DECPOMDP_FUZZ_SECONDS} -rss_limit_mb=2048 -timeout=10
      -print_final_stats=1 -artifact_prefix=${CMAKE_CURRENT_BINARY_DIR}/crash-${_name}- ${_found}
      ${CMAKE_CURRENT_SOURCE_DIR}/corpus/${_name})
endforeach()
