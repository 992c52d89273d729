# cmake -DSMORPHI=<program> -DMPIRUN=<mpirun;-np> -DWORK=<dir> -P smorphi_train.cmake
# `smorphi train` under mpirun equals one process with the same seed and num_envs, byte for
# byte, for any split over ranks and threads (-np 1 --threads 2, -np 2 --threads 1, -np 3),
# a feed-forward and a recurrent team, and a run resumed under another split.
file(REMOVE_RECURSE ${WORK})
include(${CMAKE_CURRENT_LIST_DIR}/../smorphi_train/run_smorphi.cmake)

function(mpi_run ranks)
  execute_process(COMMAND ${MPIRUN} ${ranks} ${SMORPHI} ${ARGN} OUTPUT_VARIABLE _out ERROR_VARIABLE _err
    RESULT_VARIABLE _rc)
  if(NOT _rc EQUAL 0)
    message(FATAL_ERROR "mpirun -np ${ranks} smorphi ${ARGN} failed (${_rc}): ${_out}${_err}")
  endif()
endfunction()

function(same a b)
  foreach(_file policy.ckpt policy-best.ckpt progress.csv)
    file(SHA256 ${a}/${_file} _a)
    file(SHA256 ${b}/${_file} _b)
    if(NOT _a STREQUAL _b)
      message(FATAL_ERROR "${b}/${_file} differs from ${a}/${_file}")
    endif()
  endforeach()
endfunction()

set(_world --size 13 --agents 2 --seed 3 --max-steps 40 --eval-interval 1 --eval-episodes 1 --mask --quiet
  --set num_envs=6 --set batch_size=384 --set minibatch_size=128 --set epochs=2)
foreach(_variant feedforward recurrent)
  set(_train train ${_world} --steps 1536)
  if(_variant STREQUAL "recurrent")
    list(APPEND _train --generated --set recurrent=16 --set recurrent_chunk=8)
  endif()
  set(_dir ${WORK}/${_variant})
  run(${_train} --threads 2 --out ${_dir}/alone)
  mpi_run(2 ${_train} --threads 1 --out ${_dir}/np2)
  same(${_dir}/alone ${_dir}/np2)
  mpi_run(3 ${_train} --threads 1 --out ${_dir}/np3)
  same(${_dir}/alone ${_dir}/np3)
  if(EXISTS ${_dir}/np2/imitation.csv OR NOT EXISTS ${_dir}/np2/summary.json)
    message(FATAL_ERROR "${_dir}/np2: rank 0's files are not as one process writes them")
  endif()
endforeach()

# Half the budget on 2 ranks, the rest on 3: the same run.
set(_dir ${WORK}/feedforward)
mpi_run(2 train ${_world} --steps 768 --threads 1 --out ${_dir}/resumed)
mpi_run(3 train ${_world} --steps 1536 --threads 1 --resume ${_dir}/resumed --out ${_dir}/resumed)
same(${_dir}/alone ${_dir}/resumed)
