# Runs under mpirun (2 and 3 ranks, oversubscribed): MpiGroup's collectives, a library run
# spread over the ranks, and `smorphi train` / `smorphi compare` spread over them against
# one process, byte for byte. Skipped, saying so, where this build has no MPI.
if(NOT DECPOMDP_HAS_MPI OR NOT MPIEXEC_EXECUTABLE)
  add_test(NAME mpi:skipped COMMAND ${CMAKE_COMMAND} -E echo
    "MPI is not installed (libopenmpi-dev, openmpi-bin; scripts/setup.sh installs them): the MPI tests are skipped")
  set_tests_properties(mpi:skipped PROPERTIES SKIP_REGULAR_EXPRESSION "the MPI tests are skipped")
  return()
endif()

# As root, Open MPI refuses to start without these (its documented override).
set(_mpi_environment OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1 OMPI_MCA_rmaps_base_oversubscribe=1)
set(_mpirun ${MPIEXEC_EXECUTABLE} ${MPIEXEC_PREFLAGS})

add_executable(mpi_group_test test_mpi_group.cpp)
target_link_libraries(mpi_group_test PRIVATE decpomdp::mpi decpomdp_program_options)
target_include_directories(mpi_group_test PRIVATE ${PROJECT_SOURCE_DIR}/tests/ppo ${PROJECT_SOURCE_DIR}/tests/train)
foreach(_ranks 2 3)
  add_test(NAME mpi:group_${_ranks}_ranks
    COMMAND ${_mpirun} ${MPIEXEC_NUMPROC_FLAG} ${_ranks} $<TARGET_FILE:mpi_group_test>)
  set_tests_properties(mpi:group_${_ranks}_ranks PROPERTIES ENVIRONMENT "${_mpi_environment}"
    PASS_REGULAR_EXPRESSION "all checks passed on ${_ranks} ranks" PROCESSORS 2)
endforeach()

if(TARGET smorphi)
  foreach(_script train compare)
    add_test(NAME mpi:smorphi_${_script}
      COMMAND ${CMAKE_COMMAND} -DSMORPHI=$<TARGET_FILE:smorphi> "-DMPIRUN=${_mpirun};${MPIEXEC_NUMPROC_FLAG}"
        -DWORK=${CMAKE_CURRENT_BINARY_DIR}/${_script} -P ${CMAKE_CURRENT_SOURCE_DIR}/smorphi_${_script}.cmake)
    set_tests_properties(mpi:smorphi_${_script} PROPERTIES ENVIRONMENT "${_mpi_environment}" PROCESSORS 2)
  endforeach()
endif()
