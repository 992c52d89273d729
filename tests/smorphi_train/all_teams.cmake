# cmake -DSMORPHI=<program> -DPOLICIES=<shipped policies> -DWORK=<dir> -P all_teams.cmake
# One policy for every team at a test-sized budget: DAgger over generated maps of two
# settings (--mix) into the team-invariant observation (--neighbours); the policy records
# what it needs and plays teams and maps of sizes it never saw with no other flag, while a
# policy of the paper's observation still refuses another team.
file(REMOVE_RECURSE ${WORK})
include(${CMAKE_CURRENT_LIST_DIR}/run_smorphi.cmake)

run(train --generated --mix 13:2,16:3 --neighbours 2 --mask --imitate 2 --imitate-episodes 4 --steps 0 --seed 1
  --threads 2 --quiet --out ${WORK}/mix)
file(READ ${WORK}/mix/config.json _config)
string(JSON _mix GET "${_config}" smorphi mix)
string(JSON _agents GET "${_config}" smorphi agents)
string(JSON _maps GET "${_config}" smorphi maps)
if(NOT _mix STREQUAL "13:2,16:3" OR NOT _agents EQUAL 3 OR NOT _maps STREQUAL "generated:16")
  message(FATAL_ERROR "config.json: mix '${_mix}', agents ${_agents}, maps '${_maps}' (expected the largest team, 16:3)")
endif()
file(STRINGS ${WORK}/mix/imitation.csv _rounds)
list(LENGTH _rounds _lines)
if(NOT _lines EQUAL 3)
  message(FATAL_ERROR "imitation.csv: ${_lines} lines, expected a header and 2 rounds")
endif()

foreach(_team "13;1" "13;2" "18;4" "24;6")
  list(GET _team 0 _size)
  list(GET _team 1 _robots)
  run(eval --generated ${_size}:1:1 --agents ${_robots} --policy ${WORK}/mix/policy.ckpt --episodes 1 --seed 1 --json
    --max-steps 50)
  string(JSON _steps GET "${_out}" mean_steps)
  string(JSON _agents GET "${_out}" agents)
  if(NOT _agents EQUAL ${_robots} OR _steps GREATER 50)
    message(FATAL_ERROR "eval at ${_size}:${_robots}: ${_out}")
  endif()
endforeach()

execute_process(COMMAND ${SMORPHI} eval --generated 13:1:1 --agents 3 --policy ${POLICIES}/13x13-2-paper.ckpt
  --episodes 1 --seed 1 ERROR_VARIABLE _err RESULT_VARIABLE _rc)
if(_rc EQUAL 0 OR NOT _err MATCHES "trained with --agents 2, not 3")
  message(FATAL_ERROR "a policy of the paper's observation took another team (${_rc}): ${_err}")
endif()
