# run(ARGS...): runs ${SMORPHI} ARGS, fails the test with its output unless it exits 0,
# and leaves its standard output in _out and its standard error in _err.
function(run)
  execute_process(COMMAND ${SMORPHI} ${ARGN} OUTPUT_VARIABLE _out ERROR_VARIABLE _err RESULT_VARIABLE _rc)
  if(NOT _rc EQUAL 0)
    message(FATAL_ERROR "smorphi ${ARGN} failed (${_rc}): ${_out}${_err}")
  endif()
  set(_out "${_out}" PARENT_SCOPE)
  set(_err "${_err}" PARENT_SCOPE)
endfunction()
