# cmake -DSMORPHI=<program> -DMAPS=<maps dir> -DWORK=<dir> -P compare.cmake
# A test-sized `smorphi compare` (two algorithms x two seeds, two baselines): its files
# hold every row with intervals around the estimates, the marl-eval layout, and the curves;
# a second call reuses the runs and gives the same results; other settings are refused.
file(REMOVE_RECURSE ${WORK})
set(_dir ${WORK}/cmp)
set(_settings compare --size 13 --agents 2 --algos mappo,ippo --seeds 2 --steps 512 --episodes 2 --mask --threads 2
  --eval-interval 1 --set num_envs=2 --set batch_size=256 --set minibatch_size=128 --set epochs=1 --set hidden_sizes=16)
set(_common ${_settings} --out ${_dir})

include(${CMAKE_CURRENT_LIST_DIR}/run_smorphi.cmake)

run(${_common})
if(NOT _out MATCHES "\\| mappo \\| 2 \\|.*\\| ippo \\| 2 \\|.*\\| greedy \\| 2 \\|.*\\| random \\| 2 \\|")
  message(FATAL_ERROR "the table lacks a row:\n${_out}")
endif()
foreach(_file compare.json marl_eval.json curves.svg table.md mappo/seed-1/policy.ckpt ippo/seed-2/policy.ckpt)
  if(NOT EXISTS ${_dir}/${_file})
    message(FATAL_ERROR "the comparison folder lacks ${_file}")
  endif()
endforeach()

file(READ ${_dir}/compare.json _first)
string(JSON _rows LENGTH "${_first}" rows)
if(NOT _rows EQUAL 4)
  message(FATAL_ERROR "compare.json: ${_rows} rows")
endif()
foreach(_row 0 1 2 3)
  foreach(_metric coverage steps return)
    foreach(_stat mean iqm)
      string(JSON _v GET "${_first}" rows ${_row} ${_metric} ${_stat} value)
      string(JSON _lo GET "${_first}" rows ${_row} ${_metric} ${_stat} ci95 0)
      string(JSON _hi GET "${_first}" rows ${_row} ${_metric} ${_stat} ci95 1)
      if(_lo GREATER _v OR _v GREATER _hi)
        message(FATAL_ERROR "row ${_row} ${_metric} ${_stat}: ${_v} outside [${_lo}, ${_hi}]")
      endif()
    endforeach()
    string(JSON _maps LENGTH "${_first}" rows ${_row} ${_metric} scores_by_task)
    string(JSON _runs LENGTH "${_first}" rows ${_row} ${_metric} scores_by_task 0)
    if(NOT _maps EQUAL 3 OR NOT _runs EQUAL 2)
      message(FATAL_ERROR "row ${_row} ${_metric}: scores of ${_maps} maps x ${_runs} runs")
    endif()
  endforeach()
endforeach()
# The greedy planner covers every test map.
string(JSON _name GET "${_first}" rows 2 name)
string(JSON _greedy GET "${_first}" rows 2 coverage mean value)
if(NOT _name STREQUAL "greedy" OR NOT _greedy EQUAL 100)
  message(FATAL_ERROR "row 2: ${_name} with coverage ${_greedy}")
endif()

file(READ ${_dir}/marl_eval.json _marl)
string(JSON _count GET "${_marl}" smorphi test-13_2 ippo run_2 step_0 step_count)
string(JSON _episodes LENGTH "${_marl}" smorphi test-13_3 mappo run_1 absolute_metrics coverage)
string(JSON _returns LENGTH "${_marl}" smorphi test-13_1 random run_2 absolute_metrics episode_return)
if(NOT _count EQUAL 512 OR NOT _episodes EQUAL 2 OR NOT _returns EQUAL 2)
  message(FATAL_ERROR "marl_eval.json: step_count ${_count}, ${_episodes} coverages, ${_returns} returns")
endif()

file(READ ${_dir}/curves.svg _svg)
if(NOT _svg MATCHES "^<svg .*<polygon.*mappo.*ippo.*</svg>\n$")
  message(FATAL_ERROR "curves.svg lacks the bands or the legend")
endif()

# Again: every run is reused and the results are the same.
run(${_common})
string(REGEX MATCHALL "reusing the completed run" _reused "${_err}")
list(LENGTH _reused _reused)
file(READ ${_dir}/compare.json _second)
if(NOT _reused EQUAL 4 OR NOT _first STREQUAL _second)
  message(FATAL_ERROR "the second comparison reused ${_reused} runs or changed compare.json:\n${_err}")
endif()

# The same runs on the comparison maps, into another folder.
run(${_settings} --eval-maps compare --runs ${_dir} --out ${WORK}/on-compare-maps)
string(REGEX MATCHALL "reusing the completed run" _reused "${_err}")
list(LENGTH _reused _reused)
file(READ ${WORK}/on-compare-maps/compare.json _other)
string(JSON _map GET "${_other}" eval_maps 2)
if(NOT _reused EQUAL 4 OR NOT _map STREQUAL "compare-13_3")
  message(FATAL_ERROR "evaluating the runs on the comparison maps: ${_reused} runs reused, map ${_map}")
endif()

# Other settings in the same folder are refused without --overwrite.
execute_process(COMMAND ${SMORPHI} ${_common} --set entropy_coef=0.1 RESULT_VARIABLE _rc ERROR_VARIABLE _err)
if(_rc EQUAL 0 OR NOT _err MATCHES "holds a run with other settings \\(hyperparameters differ\\); pass --overwrite")
  message(FATAL_ERROR "a comparison with other settings was not refused (${_rc}): ${_err}")
endif()
message("compare: ok")
