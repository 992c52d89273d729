# Installs the package into a folder of the build tree, then builds and runs a separate
# project against it with find_package(decpomdp).
if(DECPOMDP_SANITIZE)
  return()  # the package is the same in every configuration; test it once
endif()
set(_prefix ${CMAKE_CURRENT_BINARY_DIR}/prefix)
add_test(NAME install:tree COMMAND ${CMAKE_COMMAND} --install ${PROJECT_BINARY_DIR} --prefix ${_prefix})
set_tests_properties(install:tree PROPERTIES FIXTURES_SETUP installed_package)
add_test(NAME install:find_package_consumer
  COMMAND ${CMAKE_CTEST_COMMAND}
    --build-and-test ${CMAKE_CURRENT_SOURCE_DIR}/consumer ${CMAKE_CURRENT_BINARY_DIR}/consumer
    --build-generator ${CMAKE_GENERATOR}
    --build-options -DCMAKE_PREFIX_PATH=${_prefix} -DCMAKE_BUILD_TYPE=Release
      -DCMAKE_CXX_COMPILER=${CMAKE_CXX_COMPILER}
    --test-command consumer)
set_tests_properties(install:find_package_consumer PROPERTIES
  FIXTURES_REQUIRED installed_package
  PASS_REGULAR_EXPRESSION "consumer: decpomdp [0-9]+\\.[0-9]+\\.[0-9]+ ok")

# The installed smorphi program finds the installed maps, not the source tree's.
if(TARGET smorphi)
  add_test(NAME install:smorphi_finds_installed_maps COMMAND ${_prefix}/bin/smorphi train --help)
  set_tests_properties(install:smorphi_finds_installed_maps PROPERTIES
    FIXTURES_REQUIRED installed_package
    PASS_REGULAR_EXPRESSION "--maps-dir TEXT=${_prefix}/share/decpomdp/smorphi/maps\n")
endif()
