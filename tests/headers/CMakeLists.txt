# Every public header compiles on its own (no hidden include-order dependencies).
if(NOT DECPOMDP_HEADER_CHECK)
  return()
endif()
file(GLOB_RECURSE _headers CONFIGURE_DEPENDS RELATIVE ${PROJECT_SOURCE_DIR}
  ${PROJECT_SOURCE_DIR}/include/*.hpp ${PROJECT_SOURCE_DIR}/plugins/*/include/*.hpp)
if(NOT DECPOMDP_HAS_MPI)
  list(REMOVE_ITEM _headers include/decpomdp/distributed/mpi.hpp)
endif()
set(_sources "")
foreach(_header IN LISTS _headers)
  string(REGEX REPLACE "^(include|plugins/[^/]+/include)/" "" _include "${_header}")
  string(MAKE_C_IDENTIFIER "${_include}" _id)
  set(_source ${CMAKE_CURRENT_BINARY_DIR}/${_id}.cpp)
  # Included twice: the second inclusion checks the include guard.
  file(CONFIGURE OUTPUT ${_source} CONTENT "#include <${_include}>\n#include <${_include}>\n")
  list(APPEND _sources ${_source})
endforeach()
add_library(header_self_containment OBJECT ${_sources})
target_link_libraries(header_self_containment PRIVATE decpomdp::smorphi decpomdp_program_options
  $<TARGET_NAME_IF_EXISTS:decpomdp::mpi>)
target_compile_options(header_self_containment PRIVATE -O0)
