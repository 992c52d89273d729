find_package(Catch2 2.13 REQUIRED)
include(Catch)
include(DecpomdpTesting)

add_library(decpomdp_catch_main OBJECT main.cpp)
target_link_libraries(decpomdp_catch_main PUBLIC Catch2::Catch2 decpomdp_program_flags)
target_compile_features(decpomdp_catch_main PUBLIC cxx_std_20)

# Every folder with a CMakeLists.txt is a test suite (they mirror include/ and plugins/).
file(GLOB _suites LIST_DIRECTORIES true RELATIVE ${CMAKE_CURRENT_SOURCE_DIR} ${CMAKE_CURRENT_SOURCE_DIR}/*)
list(SORT _suites)
foreach(_suite IN LISTS _suites)
  if(IS_DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR}/${_suite} AND EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${_suite}/CMakeLists.txt)
    add_subdirectory(${_suite})
  endif()
endforeach()
