# cmake -DSMORPHI=<program> -DMAPS=<maps dir> -DWORK=<dir> -P train_then_eval.cmake
# Trains for two tiny iterations, resumes to four, checks the run folder, then evaluates
# the best and the last policy with the decentralised actors on an unseen test map; then
# the generated-map, next-step and imitation options.
cmake_policy(SET CMP0007 NEW)  # keep the empty list elements of the tables below
file(REMOVE_RECURSE ${WORK})
file(MAKE_DIRECTORY ${WORK})
set(_run ${WORK}/run)
set(_common train --size 13 --agents 2 --seed 3 --threads 2 --max-steps 40 --eval-interval 1 --eval-episodes 1 --mask
  --set num_envs=2 --set batch_size=256 --set minibatch_size=128 --set epochs=1 --set hidden_sizes=16 --quiet --out ${_run})

include(${CMAKE_CURRENT_LIST_DIR}/run_smorphi.cmake)

run(${_common} --steps 512)
run(${_common} --steps 1024 --resume ${_run})
if(NOT _out MATCHES "status: completed\ntimesteps: 1024\n")
  message(FATAL_ERROR "the resumed run did not reach 1024 timesteps:\n${_out}")
endif()

# A resume in another world is refused before anything is written, naming what changed.
execute_process(COMMAND ${SMORPHI} ${_common} --steps 2048 --window 5 --resume ${_run}
  OUTPUT_VARIABLE _o ERROR_VARIABLE _e RESULT_VARIABLE _rc)
if(NOT _rc EQUAL 1 OR NOT _e MATCHES "^smorphi: error: --resume: .* was trained in another world \\(/window: 6 before, 5 now\\)")
  message(FATAL_ERROR "a resume with another window was not refused (${_rc}): ${_o}${_e}")
endif()

# A signal is sent once the run has reached a given point (a file exists), never after a
# fixed time: `signal_when(SIGNAL FILE OUT_DIR)` runs the short training run below into
# OUT_DIR and sends SIGNAL as soon as FILE (in OUT_DIR) exists.
find_program(_sh sh REQUIRED)
function(signal_when signal file dir)
  execute_process(COMMAND ${_sh} -c
    "\"$0\" \"$@\" & pid=$!; until [ -e '${dir}/${file}' ] || ! kill -0 $pid 2>/dev/null; do sleep 0.1; done; kill -${signal} $pid 2>/dev/null; wait $pid"
    ${SMORPHI} train --size 13 --agents 2 --seed 3
    --threads 2 --eval-interval 1 --eval-episodes 1 --set num_envs=2 --set batch_size=256 --set minibatch_size=128
    --set epochs=1 --set hidden_sizes=16 --quiet --steps 1000000000 --out ${dir}
    OUTPUT_VARIABLE _o ERROR_VARIABLE _e RESULT_VARIABLE _rc)
  set(_o "${_o}" PARENT_SCOPE)
  set(_e "${_e}" PARENT_SCOPE)
  set(_rc "${_rc}" PARENT_SCOPE)
endfunction()

# Ctrl-C (SIGINT) after the first evaluation saves the run and exits with status 130, the
# summary naming the metrics.
signal_when(INT policy-best.ckpt ${WORK}/interrupted)
if(NOT _rc EQUAL 130 OR NOT _o MATCHES "status: interrupted\n.*last evaluation: greedy coverage [1-9][0-9]*[.][0-9]+ %.*best evaluation: sampled coverage")
  message(FATAL_ERROR "an interrupted run: status ${_rc}, ${_o}${_e}")
endif()

# Killed outright (SIGKILL: nothing runs at exit) once config.json is written, the run's
# config.json already says what the world was, so a resume in another world is still refused.
signal_when(KILL config.json ${WORK}/killed)
file(READ ${WORK}/killed/config.json _killed_config)
string(JSON _window GET "${_killed_config}" smorphi window)
execute_process(COMMAND ${SMORPHI} train --size 13 --agents 2 --seed 3 --threads 2 --window 5 --quiet
  --steps 1000000000 --resume ${WORK}/killed --out ${WORK}/killed OUTPUT_VARIABLE _o ERROR_VARIABLE _e RESULT_VARIABLE _rc)
if(NOT _window EQUAL 6 OR NOT _rc EQUAL 1 OR NOT _e MATCHES "was trained in another world \\(/window: 6 before, 5 now\\)")
  message(FATAL_ERROR "a killed run: window ${_window} in config.json; resume with another window (${_rc}): ${_o}${_e}")
endif()

# A folder that holds a run is never trained over without --overwrite.
execute_process(COMMAND ${SMORPHI} ${_common} --steps 512 OUTPUT_VARIABLE _o ERROR_VARIABLE _e RESULT_VARIABLE _rc)
if(_rc EQUAL 0 OR NOT _e MATCHES "already holds a training run")
  message(FATAL_ERROR "training over an existing run was not refused (${_rc}): ${_o}${_e}")
endif()

foreach(_file config.json progress.csv summary.json policy.ckpt policy-best.ckpt curves.svg)
  if(NOT EXISTS ${_run}/${_file})
    message(FATAL_ERROR "the run folder lacks ${_file}")
  endif()
endforeach()

file(READ ${_run}/config.json _config)
string(JSON _algo GET "${_config}" algorithm)
string(JSON _agents GET "${_config}" smorphi agents)
string(JSON _maps LENGTH "${_config}" smorphi maps)
string(JSON _batch GET "${_config}" config batch_size)
if(NOT _algo STREQUAL "mappo" OR NOT _agents EQUAL 2 OR NOT _maps EQUAL 6 OR NOT _batch EQUAL 256)
  message(FATAL_ERROR "config.json: algorithm ${_algo}, agents ${_agents}, ${_maps} maps, batch ${_batch}")
endif()

file(READ ${_run}/summary.json _summary)
string(JSON _timesteps GET "${_summary}" timesteps)
string(JSON _coverage GET "${_summary}" best_sampled_coverage)
if(NOT _timesteps EQUAL 1024 OR _coverage LESS 0 OR _coverage GREATER 100)
  message(FATAL_ERROR "summary.json: timesteps ${_timesteps}, best coverage ${_coverage}")
endif()

# One header and one row per iteration (four), the resumed rows appended to the first two.
file(STRINGS ${_run}/progress.csv _rows)
list(LENGTH _rows _count)
list(GET _rows 0 _header)
if(NOT _count EQUAL 5 OR NOT _header MATCHES "^iteration,timesteps,.*mean_return.*mean_length.*eval_greedy_mean_coverage")
  message(FATAL_ERROR "progress.csv: ${_count} lines, header ${_header}")
endif()
list(GET _rows 4 _last)
if(NOT _last MATCHES "^4,1024,")
  message(FATAL_ERROR "progress.csv: last row ${_last}")
endif()

file(READ ${_run}/curves.svg _svg)
if(NOT _svg MATCHES "^<svg .*mean episode return.*<polyline.*mean episode length.*<polyline.*</svg>\n$")
  message(FATAL_ERROR "curves.svg is not the two-panel chart")
endif()

# The policy file records the world options (mask, window, robots, observation options):
# eval needs none of those flags.
foreach(_policy "policy.ckpt;policy;" "policy-best.ckpt;policy;" "policy.ckpt;policy-sampled;--sample")
  list(GET _policy 0 _file)
  list(GET _policy 1 _name)
  list(GET _policy 2 _flags)
  run(eval --map ${MAPS}/test/13_1.map --episodes 2 --seed 5 --max-steps 40 --policy ${_run}/${_file} ${_flags} --json)
  string(JSON _planner GET "${_out}" planner)
  string(JSON _episodes LENGTH "${_out}" episodes)
  string(JSON _steps GET "${_out}" episodes 0 steps)
  if(NOT _planner STREQUAL _name OR NOT _episodes EQUAL 2 OR _steps GREATER 40)
    message(FATAL_ERROR "eval --policy ${_policy}: ${_out}")
  endif()
endforeach()

# A world other than the policy's is refused with its cause.
foreach(_bad "--window;5;--window 6, not 5" "--agents;3;--agents 2, not 3" "--oracle-mask;;the mask .knowledge., not .oracle.")
  list(GET _bad 0 _flag)
  list(GET _bad 1 _value)
  list(GET _bad 2 _cause)
  execute_process(COMMAND ${SMORPHI} eval --map ${MAPS}/test/13_1.map --episodes 1 --seed 5 ${_flag} ${_value}
    --policy ${_run}/policy.ckpt RESULT_VARIABLE _rc ERROR_VARIABLE _err)
  if(_rc EQUAL 0 OR NOT _err MATCHES "policy.ckpt was trained with ${_cause}")
    message(FATAL_ERROR "eval --policy accepted ${_flag} ${_value} (${_rc}): ${_err}")
  endif()
endforeach()

# Training on generated maps: config.json says so and lists the validation maps that choose
# policy-best.ckpt.
set(_generated ${WORK}/generated)
run(train --size 13 --agents 2 --seed 3 --threads 2 --max-steps 40 --eval-interval 1 --eval-episodes 1 --generated
  --set num_envs=2 --set batch_size=256 --set minibatch_size=128 --set epochs=1 --set hidden_sizes=16 --quiet
  --steps 256 --out ${_generated})
file(READ ${_generated}/config.json _config)
string(JSON _maps GET "${_config}" smorphi maps)
string(JSON _validation LENGTH "${_config}" smorphi validation_maps)
if(NOT _maps STREQUAL "generated:13" OR _validation LESS 8)
  message(FATAL_ERROR "config.json of a generated-map run: maps ${_maps}, ${_validation} validation maps")
endif()

# The next-step option, with plans that give way: recorded in config.json and in the policy.
set(_hint ${WORK}/hint)
run(train --size 13 --agents 2 --seed 3 --threads 2 --max-steps 40 --eval-interval 1 --eval-episodes 1
  --set num_envs=2 --set batch_size=256 --set minibatch_size=128 --set epochs=1 --set hidden_sizes=16 --quiet
  --next-step --share-shapes --give-way --steps 256 --out ${_hint})
file(READ ${_hint}/config.json _config)
string(JSON _next GET "${_config}" smorphi next_step)
string(JSON _give_way GET "${_config}" smorphi give_way)
if(NOT _next OR NOT _give_way)
  message(FATAL_ERROR "config.json does not record the next-step and give-way options")
endif()
# Without the flags its policy still gets the options (the file records them), so its
# observations fit; with --give-way it agrees (a file without the option refuses it).
run(eval --map ${MAPS}/test/13_1.map --episodes 1 --seed 5 --max-steps 40 --policy ${_hint}/policy.ckpt)
run(eval --map ${MAPS}/test/13_1.map --episodes 1 --seed 5 --max-steps 40 --policy ${_hint}/policy.ckpt --give-way)
# Imitation of the greedy planner before PPO: a row per DAgger round in imitation.csv, the
# rounds in config.json, and with no PPO budget the imitated policy is the one written. The
# student has a convolutional encoder of its window's planes.
set(_imitated ${WORK}/imitated)
run(train --size 13 --agents 2 --seed 3 --threads 2 --max-steps 60 --eval-interval 1 --eval-episodes 1 --generated
  --mask --set hidden_sizes=16 --set conv_filters=4 --quiet --imitate 2 --imitate-episodes 2 --imitate-epochs 2
  --steps 0 --out ${_imitated})
file(STRINGS ${_imitated}/imitation.csv _rows)
list(LENGTH _rows _row_count)
list(GET _rows 0 _header)
list(GET _rows 2 _round1)
if(NOT _row_count EQUAL 3 OR NOT _header STREQUAL "round,teacher_share,samples,unlearnable,success_rate,mean_steps,loss,accuracy"
   OR NOT _round1 MATCHES "^1,0.5,[1-9][0-9]*,")
  message(FATAL_ERROR "imitation.csv: ${_rows}")
endif()
file(READ ${_imitated}/config.json _config)
string(JSON _rounds GET "${_config}" smorphi imitation rounds)
if(NOT _rounds EQUAL 2 OR NOT EXISTS ${_imitated}/policy-best.ckpt)
  message(FATAL_ERROR "config.json records ${_rounds} imitation rounds, or policy-best.ckpt is missing")
endif()
run(eval --map ${MAPS}/test/13_1.map --episodes 1 --seed 5 --max-steps 40 --policy ${_imitated}/policy.ckpt)
# PPO from the imitated file trains the file's network as it is (config.json: its one layer
# of 16, not the preset's, and its encoder of the six 6 x 6 window planes), and a --set that
# changes it is refused, naming the field.
set(_continue train --size 13 --agents 2 --seed 3 --threads 2 --max-steps 60 --eval-interval 0 --eval-episodes 1
  --generated --mask --set num_envs=2 --set batch_size=128 --set minibatch_size=64 --steps 128 --quiet
  --start-from ${_imitated}/policy.ckpt --out ${WORK}/continued)
run(${_continue})
file(READ ${WORK}/continued/config.json _config)
string(JSON _layers GET "${_config}" config hidden_sizes)
string(REGEX REPLACE "[ \n]" "" _layers "${_layers}")
string(JSON _filters GET "${_config}" config conv_filters)
string(JSON _planes GET "${_config}" config conv_planes)
string(REGEX REPLACE "[ \n]" "" _planes "${_planes}")
if(NOT _filters EQUAL 4 OR NOT _planes STREQUAL "[6,6,6]")
  message(FATAL_ERROR "PPO from a file with an encoder of 4 filters trained ${_filters} filters over ${_planes}")
endif()
execute_process(COMMAND ${SMORPHI} ${_continue} --overwrite --set hidden_sizes=32 ERROR_VARIABLE _err RESULT_VARIABLE _rc)
if(NOT _layers STREQUAL "[16]" OR _rc EQUAL 0
   OR NOT _err MATCHES "trains the file's network as it is [(]/hidden_sizes/0: 16 before, 32 now[)]")
  message(FATAL_ERROR "PPO from a file trained the layers ${_layers}; --set hidden_sizes=32 (${_rc}): ${_err}")
endif()
# The same rounds labelled by the team's own plans, the reconfigurations weighing 4:
# config.json names the teacher and the weight, and the teacher's own round 0 plays other
# episodes than the greedy planner's.
set(_planned ${WORK}/imitated_by_plans)
run(train --size 13 --agents 2 --seed 3 --threads 2 --max-steps 60 --eval-interval 1 --eval-episodes 1 --generated
  --mask --set hidden_sizes=16 --quiet --imitate 2 --imitate-episodes 2 --imitate-epochs 2 --steps 0
  --teacher plans --imitate-reconfigure-weight 4 --out ${_planned})
file(READ ${_planned}/config.json _config)
string(JSON _teacher GET "${_config}" smorphi imitation teacher)
string(JSON _weight GET "${_config}" smorphi imitation reconfigure_weight)
file(STRINGS ${_planned}/imitation.csv _planned_rows)
list(GET _planned_rows 1 _planned_round0)
list(GET _rows 1 _round0)
if(NOT _teacher STREQUAL "plans" OR NOT _weight EQUAL 4 OR _planned_round0 STREQUAL _round0)
  message(FATAL_ERROR "teacher ${_teacher}, reconfiguration weight ${_weight}; round 0 by the plans "
                      "${_planned_round0}, by the planner ${_round0}")
endif()
# Value decomposition: QMIX trains (its columns in progress.csv, gradient steps taken once
# the buffer holds a batch), resumes, and its greedy-only policy evaluates with no flag;
# --imitate and --preset are PPO's and are refused for it.
set(_qmix ${WORK}/qmix)
set(_qmix_flags train --size 13 --agents 2 --seed 3 --threads 2 --max-steps 20 --eval-interval 2 --eval-episodes 1
  --generated --mask --algo qmix --set num_envs=2 --set steps=10 --set batch_episodes=2 --set buffer_episodes=4
  --set hidden=8 --set recurrent=8 --set mixing_embed=4 --set hypernet_hidden=4 --quiet --out ${_qmix})
run(${_qmix_flags} --steps 120)
run(${_qmix_flags} --steps 200 --resume ${_qmix})
file(STRINGS ${_qmix}/progress.csv _rows)
list(GET _rows 0 _header)
list(GET _rows 10 _last)
if(NOT _header MATCHES ",loss,q_taken,target,grad_norm,epsilon,buffer," OR NOT _last MATCHES "^10,200,10,")
  message(FATAL_ERROR "qmix progress.csv: ${_rows}")
endif()
file(READ ${_qmix}/config.json _config)
string(JSON _algo GET "${_config}" algorithm)
string(JSON _buffer GET "${_config}" config buffer_episodes)
if(NOT _algo STREQUAL "qmix" OR NOT _buffer EQUAL 4)
  message(FATAL_ERROR "qmix config.json: ${_config}")
endif()
run(eval --map ${MAPS}/test/13_1.map --episodes 1 --seed 5 --max-steps 20 --policy ${_qmix}/policy.ckpt --json)
foreach(_ppo_only IN ITEMS "--imitate;2" "--preset;default")
  execute_process(COMMAND ${SMORPHI} train --size 13 --algo vdn ${_ppo_only} --out ${WORK}/vdn_refused
    OUTPUT_VARIABLE _o ERROR_VARIABLE _e RESULT_VARIABLE _rc)
  if(NOT _rc EQUAL 1 OR NOT _e MATCHES "mappo and ippo only, not vdn")
    message(FATAL_ERROR "smorphi train --algo vdn ${_ppo_only} was not refused (${_rc}): ${_o}${_e}")
  endif()
endforeach()
# Another shape set (--shapes): recorded in config.json and in the policy, whose eval needs
# no flag; fixed robots of any of its shapes; another set given with the policy is refused,
# naming the shapes.
set(_shapes ${SOURCE}/plugins/smorphi/shapes)
set(_tetro ${WORK}/tetrominoes)
run(train --size 13 --agents 2 --seed 3 --threads 2 --max-steps 40 --eval-interval 1 --eval-episodes 1 --generated
  --mask --shapes ${_shapes}/tetrominoes.json --fixed-shapes -,T --set num_envs=2 --set batch_size=256
  --set minibatch_size=128 --set epochs=1 --set hidden_sizes=16 --quiet --steps 256 --out ${_tetro})
file(READ ${_tetro}/config.json _config)
string(JSON _shape_count LENGTH "${_config}" smorphi shapes shapes)
string(JSON _fixed GET "${_config}" smorphi fixed_shapes)
if(NOT _shape_count EQUAL 7 OR NOT _fixed STREQUAL "-,T")
  message(FATAL_ERROR "config.json of a tetromino run: ${_shape_count} shapes, fixed ${_fixed}")
endif()
run(eval --map ${MAPS}/test/13_1.map --episodes 1 --seed 5 --max-steps 40 --policy ${_tetro}/policy.ckpt
  --trace ${WORK}/tetromino.jsonl)
file(STRINGS ${WORK}/tetromino.jsonl _header LIMIT_COUNT 1)
string(JSON _trace_shapes LENGTH "${_header}" shapes shapes)
if(NOT _trace_shapes EQUAL 7)
  message(FATAL_ERROR "the trace header does not hold the seven shapes: ${_header}")
endif()
run(render --trace ${WORK}/tetromino.jsonl --out ${WORK}/tetromino.svg)
execute_process(COMMAND ${SMORPHI} eval --map ${MAPS}/test/13_1.map --episodes 1 --seed 5 --shapes
  ${_shapes}/smorphi.json --policy ${_tetro}/policy.ckpt RESULT_VARIABLE _rc ERROR_VARIABLE _err)
if(_rc EQUAL 0 OR NOT _err MATCHES "policy.ckpt was trained with the shapes O, I, J, L, T, S, Z, not the --shapes file's O, I")
  message(FATAL_ERROR "eval --policy accepted another shape set (${_rc}): ${_err}")
endif()
execute_process(COMMAND ${SMORPHI} eval --map ${MAPS}/test/13_1.map --episodes 1 --seed 5 --shapes
  ${_shapes}/tetrominoes.json --policy ${_run}/policy.ckpt RESULT_VARIABLE _rc ERROR_VARIABLE _err)
if(_rc EQUAL 0 OR NOT _err MATCHES "policy.ckpt was trained with the shapes \\[\"O\",\"I\"\\], not")
  message(FATAL_ERROR "an O/I policy accepted the tetromino set (${_rc}): ${_err}")
endif()
message("train, resume, imitate, shapes and eval --policy: ok")
