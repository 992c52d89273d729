# cmake -DSMORPHI=<program> -DMPIRUN=<mpirun;-np> -DWORK=<dir> -P smorphi_compare.cmake
# `mpirun -np 2 smorphi compare` (the runs and evaluations spread over the ranks, rank 0
# gathering) writes what one process writes, and prints the same table.
file(REMOVE_RECURSE ${WORK})
include(${CMAKE_CURRENT_LIST_DIR}/../smorphi_train/run_smorphi.cmake)
set(_settings compare --size 13 --agents 2 --algos mappo,ippo --seeds 2 --steps 512 --episodes 2 --mask
  --eval-interval 1 --set num_envs=2 --set batch_size=256 --set minibatch_size=128 --set epochs=1 --set hidden_sizes=16)
run(${_settings} --threads 2 --out ${WORK}/alone)
string(REPLACE "${WORK}/alone" "OUT" _alone "${_out}")
execute_process(COMMAND ${MPIRUN} 2 ${SMORPHI} ${_settings} --threads 1 --out ${WORK}/np2
  OUTPUT_VARIABLE _out ERROR_VARIABLE _err RESULT_VARIABLE _rc)
if(NOT _rc EQUAL 0)
  message(FATAL_ERROR "mpirun -np 2 smorphi compare failed (${_rc}): ${_out}${_err}")
endif()
string(REPLACE "${WORK}/np2" "OUT" _spread "${_out}")
if(NOT _spread STREQUAL _alone)
  message(FATAL_ERROR "the printed table differs:\n${_alone}\nagainst\n${_spread}")
endif()
foreach(_file compare.json marl_eval.json table.md curves.svg mappo/seed-2/policy.ckpt ippo/seed-1/progress.csv)
  file(SHA256 ${WORK}/alone/${_file} _a)
  file(SHA256 ${WORK}/np2/${_file} _b)
  if(NOT _a STREQUAL _b)
    message(FATAL_ERROR "np2/${_file} differs from alone/${_file}")
  endif()
endforeach()
