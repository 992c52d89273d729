cmake_minimum_required(VERSION 3.20)

# The version has one source: include/decpomdp/version.hpp.
file(STRINGS include/decpomdp/version.hpp _version_lines REGEX "#define DECPOMDP_VERSION_(MAJOR|MINOR|PATCH) ")
foreach(_line IN LISTS _version_lines)
  string(REGEX MATCH "DECPOMDP_VERSION_([A-Z]+) ([0-9]+)" _ "${_line}")
  set(_version_${CMAKE_MATCH_1} ${CMAKE_MATCH_2})
endforeach()
project(decpomdp
  VERSION ${_version_MAJOR}.${_version_MINOR}.${_version_PATCH}
  DESCRIPTION "Header-only C++20 framework for Dec-POMDPs and cooperative multi-agent RL"
  LANGUAGES CXX)

set(_top_level OFF)
if(CMAKE_SOURCE_DIR STREQUAL PROJECT_SOURCE_DIR)
  set(_top_level ON)
endif()

option(DECPOMDP_BUILD_TESTS "Build the tests" ${_top_level})
option(DECPOMDP_BUILD_EXAMPLES "Build the examples (run as tests)" ${_top_level})
option(DECPOMDP_BUILD_TOOLS "Build the command-line programs (smorphi, dpomdp)" ${_top_level})
option(DECPOMDP_BUILD_DOCS "Add the Doxygen 'docs' target" ${_top_level})
option(DECPOMDP_BUILD_BENCHMARKS "Build the benchmarks" ${_top_level})
option(DECPOMDP_HEADER_CHECK "Compile every public header on its own (a test target)" ${_top_level})
option(DECPOMDP_BUILD_FUZZERS "Build the libFuzzer harnesses of the readers as tests (needs Clang)" OFF)
option(DECPOMDP_NATIVE "Compile this project's programs for the build machine's CPU (-march=native; results then differ between machines)" OFF)
# Results (trained policies, documented figures) depend on the instructions Eigen is built
# with; one fixed level that current x86-64 machines all run makes them the same everywhere.
set(DECPOMDP_ARCH "x86-64-v3" CACHE STRING
  "Instruction level of this project's programs on x86-64 when DECPOMDP_NATIVE is off (empty: the compiler's default)")
option(DECPOMDP_WERROR "Treat warnings in this project's programs as errors" OFF)
option(DECPOMDP_COMPILED_NETWORKS "Compile the float networks once per program of this project (decpomdp::networks) instead of in each of its files" ON)
set(DECPOMDP_MPI "AUTO" CACHE STRING
  "The MPI side (the decpomdp::mpi target, mpirun support in the programs and its tests): ON, OFF or AUTO (where MPI is found)")
set(DECPOMDP_SANITIZE "" CACHE STRING "Sanitizers for this project's programs, e.g. address,undefined")
set(DECPOMDP_SHARED_DATA_DIR "${CMAKE_CURRENT_SOURCE_DIR}/../shared/data" CACHE PATH
  "Optional benchmark data (for example dpomdp/*.dpomdp); tests that need it skip when it is absent")

if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES AND _top_level)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

list(APPEND CMAKE_MODULE_PATH ${PROJECT_SOURCE_DIR}/cmake)
include(GNUInstallDirs)
include(CMakePackageConfigHelpers)

find_package(Threads REQUIRED)
find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(Boost 1.74 REQUIRED)
find_package(nlohmann_json 3.10 REQUIRED)

# ------------------------------------------------------------------ the library
add_library(decpomdp INTERFACE)
add_library(decpomdp::decpomdp ALIAS decpomdp)
target_include_directories(decpomdp INTERFACE
  $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_compile_features(decpomdp INTERFACE cxx_std_20)
target_link_libraries(decpomdp INTERFACE Eigen3::Eigen Boost::headers nlohmann_json::nlohmann_json Threads::Threads)

# Optional: MPI for data-parallel training and distributed sweeps (distributed/mpi.hpp).
set(DECPOMDP_HAS_MPI OFF)
set(MPI_CXX_SKIP_MPICXX ON)  # MPI's C interface, from C++: no C++ bindings to link
if(DECPOMDP_MPI STREQUAL "AUTO")
  find_package(MPI COMPONENTS CXX QUIET)
  set(DECPOMDP_HAS_MPI ${MPI_CXX_FOUND})
  if(NOT MPI_CXX_FOUND)
    message(STATUS "decpomdp: MPI not found; building without it (install libopenmpi-dev for mpirun support)")
  endif()
elseif(DECPOMDP_MPI)
  find_package(MPI REQUIRED COMPONENTS CXX)
  set(DECPOMDP_HAS_MPI ON)
endif()
if(DECPOMDP_HAS_MPI)
  add_library(decpomdp_mpi INTERFACE)
  add_library(decpomdp::mpi ALIAS decpomdp_mpi)
  set_target_properties(decpomdp_mpi PROPERTIES EXPORT_NAME mpi)
  target_link_libraries(decpomdp_mpi INTERFACE decpomdp::decpomdp MPI::MPI_CXX)
  target_compile_definitions(decpomdp_mpi INTERFACE DECPOMDP_WITH_MPI=1 OMPI_SKIP_MPICXX=1 MPICH_SKIP_MPICXX=1)
  install(TARGETS decpomdp_mpi EXPORT decpomdpTargets)
endif()

# Settings for the programs this project builds (tests, examples, tools, benchmarks), never
# for consumers of the installed targets.
set(_decpomdp_arch "")
if(DECPOMDP_ARCH AND CMAKE_SYSTEM_PROCESSOR MATCHES "^(x86_64|AMD64|amd64)$")
  set(_decpomdp_arch "${DECPOMDP_ARCH}")
endif()
add_library(decpomdp_program_flags INTERFACE)
target_compile_options(decpomdp_program_flags INTERFACE
  -Wall -Wextra -Wpedantic -Wshadow -Wconversion -Wno-sign-conversion
  $<$<BOOL:${DECPOMDP_WERROR}>:-Werror>
  $<$<BOOL:${DECPOMDP_NATIVE}>:-march=native>
  $<$<AND:$<NOT:$<BOOL:${DECPOMDP_NATIVE}>>,$<BOOL:${_decpomdp_arch}>>:-march=${DECPOMDP_ARCH}>
  # With AVX-512 (-march=native on such a CPU), GCC 12 reports false maybe-uninitialized
  # warnings inside its own intrinsics headers as Eigen uses them.
  $<$<AND:$<BOOL:${DECPOMDP_NATIVE}>,$<CXX_COMPILER_ID:GNU>>:-Wno-maybe-uninitialized>)
if(DECPOMDP_SANITIZE)
  target_compile_options(decpomdp_program_flags INTERFACE
    -fsanitize=${DECPOMDP_SANITIZE} -fno-omit-frame-pointer -fno-sanitize-recover=all
    # GCC 12 reports false maybe-uninitialized warnings in libstdc++ under the sanitizers,
    # and at -O1 with AVX-512 calls the `__Y = __Y` idiom of its own intrinsics headers
    # (as Eigen uses them) uninitialized.
    $<$<CXX_COMPILER_ID:GNU>:-Wno-maybe-uninitialized>
    $<$<CXX_COMPILER_ID:GNU>:-Wno-uninitialized>)
  target_link_options(decpomdp_program_flags INTERFACE -fsanitize=${DECPOMDP_SANITIZE})
endif()
# What every program of this project links: the flags, tools/ and the float networks
# compiled once per program rather than in each of its files (include/decpomdp/nn/instances.hpp;
# a fifth to a third less time for a file that trains, docs/training.md).
add_library(decpomdp_program_options INTERFACE)
target_include_directories(decpomdp_program_options INTERFACE ${PROJECT_SOURCE_DIR}/tools)
target_link_libraries(decpomdp_program_options INTERFACE decpomdp_program_flags)
if(DECPOMDP_COMPILED_NETWORKS)
  add_library(decpomdp_networks STATIC tools/compiled_networks.cpp)
  add_library(decpomdp::networks ALIAS decpomdp_networks)
  target_link_libraries(decpomdp_networks PUBLIC decpomdp::decpomdp PRIVATE decpomdp_program_flags)
  target_compile_definitions(decpomdp_networks PUBLIC DECPOMDP_COMPILED_NETWORKS)
  target_link_libraries(decpomdp_program_options INTERFACE decpomdp_networks)
endif()

add_subdirectory(plugins/smorphi)

# ------------------------------------------------------------------ install and package
install(TARGETS decpomdp EXPORT decpomdpTargets)
install(DIRECTORY include/decpomdp DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
install(EXPORT decpomdpTargets NAMESPACE decpomdp:: DESTINATION ${CMAKE_INSTALL_DATADIR}/decpomdp/cmake)
set(DECPOMDP_INSTALL_SMORPHI_MAPS ${CMAKE_INSTALL_DATADIR}/decpomdp/smorphi/maps)
configure_package_config_file(cmake/decpomdpConfig.cmake.in
  ${PROJECT_BINARY_DIR}/decpomdpConfig.cmake
  INSTALL_DESTINATION ${CMAKE_INSTALL_DATADIR}/decpomdp/cmake
  PATH_VARS DECPOMDP_INSTALL_SMORPHI_MAPS)
# Header-only: the package is usable from any architecture.
write_basic_package_version_file(${PROJECT_BINARY_DIR}/decpomdpConfigVersion.cmake
  COMPATIBILITY SameMinorVersion ARCH_INDEPENDENT)
install(FILES ${PROJECT_BINARY_DIR}/decpomdpConfig.cmake ${PROJECT_BINARY_DIR}/decpomdpConfigVersion.cmake
  DESTINATION ${CMAKE_INSTALL_DATADIR}/decpomdp/cmake)

# ------------------------------------------------------------------ the rest
if(DECPOMDP_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(DECPOMDP_BUILD_EXAMPLES)
  if(NOT DECPOMDP_BUILD_TESTS)
    enable_testing()
  endif()
  add_subdirectory(examples)
endif()
if(DECPOMDP_BUILD_BENCHMARKS)
  add_subdirectory(bench)
endif()
if(DECPOMDP_BUILD_FUZZERS)
  enable_testing()
  add_subdirectory(fuzz)
endif()
if(DECPOMDP_BUILD_DOCS)
  add_subdirectory(docs)
endif()
