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

# A mix of one team over several map sizes keeps the paper's observation (no --neighbours):
# its policy plays that team on either size and refuses another team. In stages (a
# curriculum: a round on 13x13 maps, then one on 16x16), which config.json records.
run(train --generated --mix 13:3,16:3 --mix-schedule stages --mask --imitate 2 --imitate-episodes 2 --steps 0 --seed 1
  --threads 2 --quiet --out ${WORK}/sizes)
file(READ ${WORK}/sizes/config.json _config)
string(JSON _schedule GET "${_config}" smorphi mix_schedule)
if(NOT _schedule STREQUAL "stages")
  message(FATAL_ERROR "config.json does not record the mix's schedule: '${_schedule}'")
endif()
run(eval --generated 13:1:1 --policy ${WORK}/sizes/policy.ckpt --episodes 1 --seed 1 --json --max-steps 50)
string(JSON _agents GET "${_out}" agents)
if(NOT _agents EQUAL 3)
  message(FATAL_ERROR "the mix of one team over two sizes did not play its team of 3 on 13x13: ${_out}")
endif()
execute_process(COMMAND ${SMORPHI} eval --generated 13:1:1 --agents 2 --policy ${WORK}/sizes/policy.ckpt
  --episodes 1 --seed 1 ERROR_VARIABLE _err RESULT_VARIABLE _rc)
if(_rc EQUAL 0 OR NOT _err MATCHES "trained with --agents 3, not 2")
  message(FATAL_ERROR "the paper's observation of a mix over sizes took another team (${_rc}): ${_err}")
endif()

# PPO across the teams (ippo: a critic that takes any team), starting from the DAgger
# policy: iterations take the settings in turn, the run's own first (progress.csv's team).
run(train --generated --mix 13:2,16:3 --neighbours 2 --mask --algo ippo --start-from ${WORK}/mix/policy.ckpt
  --set num_envs=2 --set batch_size=128 --set minibatch_size=64 --steps 512 --eval-interval 0 --seed 1 --threads 2
  --quiet --out ${WORK}/mix-ppo)
file(STRINGS ${WORK}/mix-ppo/progress.csv _rows)
list(GET _rows 0 _header)
list(GET _rows 2 _second)
list(GET _rows 3 _third)
if(NOT _header MATCHES ",team$" OR NOT _second MATCHES ",1$" OR NOT _third MATCHES ",0$")
  message(FATAL_ERROR "progress.csv does not take the two teams in turn: ${_rows}")
endif()
function(expect_refused why)
  execute_process(COMMAND ${SMORPHI} train --generated --mix 13:2,16:3 --neighbours 2 --mask ${ARGN}
    --start-from ${WORK}/mix/policy.ckpt --steps 512 --seed 1 --quiet --out ${WORK}/refused
    ERROR_VARIABLE _err RESULT_VARIABLE _rc)
  if(_rc EQUAL 0 OR NOT _err MATCHES "${why}")
    message(FATAL_ERROR "train ${ARGN} --start-from was not refused for '${why}' (${_rc}): ${_err}")
  endif()
endfunction()
expect_refused("this critic cannot take teams of several sizes" --algo mappo)
expect_refused("was trained in another world [(]/window: 6 before, 5 now[)]" --algo ippo --window 5)
