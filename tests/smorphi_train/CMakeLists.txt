# `smorphi train`, `smorphi eval --policy` and `smorphi compare` at a test-sized budget:
# the run folder's files exist and parse, a resumed run continues, the trained policy
# evaluates, a comparison aggregates its runs.
if(TARGET smorphi)
  include(DecpomdpTesting)
  set(_smorphi $<TARGET_FILE:smorphi>)
  set(_maps ${DECPOMDP_SMORPHI_MAPS_DIR})
  add_test(NAME smorphi:train_then_eval
    COMMAND ${CMAKE_COMMAND} -DSMORPHI=${_smorphi} -DMAPS=${_maps} -DSOURCE=${PROJECT_SOURCE_DIR}
      -DWORK=${CMAKE_CURRENT_BINARY_DIR}/work -P ${CMAKE_CURRENT_SOURCE_DIR}/train_then_eval.cmake)
  add_test(NAME smorphi:compare
    COMMAND ${CMAKE_COMMAND} -DSMORPHI=${_smorphi} -DMAPS=${_maps} -DWORK=${CMAKE_CURRENT_BINARY_DIR}/compare
      -P ${CMAKE_CURRENT_SOURCE_DIR}/compare.cmake)
  decpomdp_add_program_test(smorphi:compare_bad_algo EXPECT_FAILURE
    COMMAND ${_smorphi} compare --size 13 --algos mappo,qtran --out ${CMAKE_CURRENT_BINARY_DIR}/bad
    EXPECT "^smorphi: error: --algos: unknown algorithm 'qtran' \\(known: mappo, ippo, vdn, qmix\\)\n$")
  # `compare --policies`: rows of trained policies, of as many files each, in their own world.
  set(_policy ${PROJECT_SOURCE_DIR}/plugins/smorphi/policies/13x13-2-best.ckpt)
  set(_policy16 ${PROJECT_SOURCE_DIR}/plugins/smorphi/policies/16x16-3-best.ckpt)
  set(_paper_policy ${PROJECT_SOURCE_DIR}/plugins/smorphi/policies/13x13-2-paper.ckpt)
  set(_give_way_policy ${PROJECT_SOURCE_DIR}/plugins/smorphi/policies/all-teams-best.ckpt)  # plans that give way, not make way
  foreach(_bad IN ITEMS "rows_of_other_lengths;a=${_policy};--policies;b=${_policy},${_policy};--policies: every row needs as many files \\(its runs\\) as the first: 'a' has 1, 'b' has 2"
                        "a_name_twice;a=${_policy};--baselines;a;--policies: the row name 'a' is given twice"
                        "no_name;${_policy};--policies: expected NAME=FILE,FILE,..., got '[^']*13x13-2-best.ckpt'"
                        "other_teams;a=${_policy},${_policy16};--policies: [^\n]*16x16-3-best.ckpt plays a team of 3, the comparison one of 2 \\(every run plays the same team\\)"
                        "other_world;a=${_policy};--window;5;[^\n]*13x13-2-best.ckpt was trained with --window 6, not 5 \\(leave the flag out to take the policy's\\)")
    list(POP_FRONT _bad _name)
    list(POP_BACK _bad _message)
    decpomdp_add_program_test(smorphi:compare_policies_rejects_${_name} EXPECT_FAILURE
      COMMAND ${_smorphi} compare --size 13 --policies ${_bad} --out ${CMAKE_CURRENT_BINARY_DIR}/bad
      EXPECT "^smorphi: error: ${_message}\n$")
  endforeach()
  # A size without shipped maps: policies play its generated maps, training is refused.
  decpomdp_add_program_test(smorphi:compare_policies_any_size
    COMMAND ${_smorphi} compare --size 24 --agents 6 --policies all-teams=${PROJECT_SOURCE_DIR}/plugins/smorphi/policies/all-teams-best.ckpt
      --baselines greedy --mask --episodes 1 --eval-maps generated:1001:1 --out ${CMAKE_CURRENT_BINARY_DIR}/size24
    EXPECT "\\| all-teams \\| 1 \\|[^\n]*\n\\| greedy \\| 1 \\|")
  decpomdp_add_program_test(smorphi:compare_training_needs_shipped_maps EXPECT_FAILURE
    COMMAND ${_smorphi} compare --size 24 --algos mappo --eval-maps generated:1001:1 --out ${CMAKE_CURRENT_BINARY_DIR}/bad
    EXPECT "^smorphi: error: [^\n]*validation: no maps of size 24 \\(24_1.map, ...\\)\n$")
  decpomdp_add_program_test(smorphi:compare_policies_excludes_training EXPECT_FAILURE
    COMMAND ${_smorphi} compare --size 13 --policies a=${_policy} --steps 100 --out ${CMAKE_CURRENT_BINARY_DIR}/bad
    EXPECT "^smorphi: error: --steps excludes --policies")
  decpomdp_add_program_test(smorphi:eval_needs_a_controller EXPECT_FAILURE
    COMMAND ${_smorphi} eval --map ${_maps}/test/13_1.map --agents 2 --episodes 1 --seed 1
    EXPECT "^smorphi: error: --planner or --policy is required\n$")
  # Plans that give way order the next-step plans on shared shapes; a file without them refuses them.
  decpomdp_add_program_test(smorphi:eval_give_way_needs_the_plans EXPECT_FAILURE
    COMMAND ${_smorphi} eval --map ${_maps}/test/13_1.map --planner greedy --next-step --give-way --episodes 1 --seed 1
    EXPECT "^smorphi: error: --give-way needs --next-step and --share-shapes [^\n]*\n$")
  decpomdp_add_program_test(smorphi:eval_give_way_refused_by_a_policy_without EXPECT_FAILURE
    COMMAND ${_smorphi} eval --map ${_maps}/test/13_1.map --policy ${_paper_policy} --give-way --episodes 1 --seed 1
    EXPECT "^smorphi: error: [^\n]*13x13-2-paper.ckpt was trained with --give-way false, not true")
  # Plans that make way need plans that give way; a file without them refuses them.
  decpomdp_add_program_test(smorphi:eval_make_way_needs_give_way EXPECT_FAILURE
    COMMAND ${_smorphi} eval --map ${_maps}/test/13_1.map --planner greedy --next-step --share-shapes --make-way
      --episodes 1 --seed 1
    EXPECT "^smorphi: error: --make-way needs --give-way [^\n]*\n$")
  decpomdp_add_program_test(smorphi:eval_make_way_refused_by_a_policy_without EXPECT_FAILURE
    COMMAND ${_smorphi} eval --map ${_maps}/test/13_1.map --policy ${_give_way_policy} --make-way
      --episodes 1 --seed 1
    EXPECT "^smorphi: error: [^\n]*all-teams-best.ckpt was trained with --make-way false, not true")
  decpomdp_add_program_test(smorphi:eval_policy_missing EXPECT_FAILURE
    COMMAND ${_smorphi} eval --map ${_maps}/test/13_1.map --agents 2 --episodes 1 --seed 1
      --policy ${CMAKE_CURRENT_BINARY_DIR}/none.ckpt
    EXPECT "^smorphi: error: [^\n]*none.ckpt[^\n]*\n$")
  decpomdp_add_program_test(smorphi:train_bad_shape EXPECT_FAILURE
    COMMAND ${_smorphi} train --size 13 --fixed-shapes O,Q --out ${CMAKE_CURRENT_BINARY_DIR}/bad
    EXPECT "^smorphi: error: --fixed-shapes: unknown shape 'Q' \\(the shapes are O, I; - for a reconfigurable robot; --shapes FILE for others\\)\n$")
  # Integer options take whole numbers that fit 64 bits: no wrap-around of "-5", no saturation.
  foreach(_bad IN ITEMS "train;--steps;-5;must be a whole number, got '-5'"
                        "train;--seed;-1;must be a whole number, got '-1'"
                        "train;--threads;0;must be at least 1"
                        "train;--imitate;-2;must be a whole number, got '-2'"
                        "train;--seed;18446744073709551616;must be at most 18446744073709551615, got '18446744073709551616'"
                        "compare;--eval-seed;99999999999999999999999999;must be at most 18446744073709551615"
                        "compare;--steps;1e6;must be a whole number, got '1e6'")
    list(GET _bad 0 _command)
    list(GET _bad 1 _option)
    list(GET _bad 2 _value)
    list(GET _bad 3 _message)
    string(MAKE_C_IDENTIFIER "${_command}${_option}_${_value}" _name)
    decpomdp_add_program_test(smorphi:rejects_${_name} EXPECT_FAILURE
      COMMAND ${_smorphi} ${_command} --size 13 ${_option} ${_value} --out ${CMAKE_CURRENT_BINARY_DIR}/bad
      EXPECT "^smorphi: error: ${_option}: ${_message}")
  endforeach()
  add_test(NAME smorphi:all_teams
    COMMAND ${CMAKE_COMMAND} -DSMORPHI=${_smorphi} -DPOLICIES=${PROJECT_SOURCE_DIR}/plugins/smorphi/policies
      -DWORK=${CMAKE_CURRENT_BINARY_DIR}/all_teams -P ${CMAKE_CURRENT_SOURCE_DIR}/all_teams.cmake)
  # A --mix run trains on generated maps (teams of several sizes in the team-invariant
  # observation), by DAgger, by PPO with a critic that takes any team (ippo), or both.
  set(_mix train --generated --imitate 1 --out ${CMAKE_CURRENT_BINARY_DIR}/bad)
  foreach(_bad IN ITEMS "--mix;13:2,16:3;--steps;0;teams of several sizes need the team-invariant observation: give --neighbours K"
                        "--mix;13:2,16:3;--neighbours;2;--algo;vdn;PPO across teams \\(--steps N\\) works with ippo, not vdn"
                        "--mix;13:2,16:3;--neighbours;2;--algo;mappo;PPO::add_team: mappo's critic input has 1026 values for a team of 2 and 1553 for the learner's team of 3: this critic cannot take teams of several sizes \\(ippo's can\\)"
                        "--mix;13:2,16:3;--agents;2;the run's own setting is the largest team, 16:3 \\(leave --size and --agents out or give those\\)"
                        "--mix;13:2,16-3;expected SIZE:ROBOTS,... \\(e.g. 13:2,16:3\\), got the entry '16-3'"
                        "--mix;13:2,9:3;SIZE must be in 11..64, got 9 in '9:3'"
                        "--mix;13:2:;expected SIZE:ROBOTS,... \\(e.g. 13:2,16:3\\), got the entry '13:2:'")
    list(POP_BACK _bad _message)
    string(MAKE_C_IDENTIFIER "${_bad}" _name)
    decpomdp_add_program_test(smorphi:train_mix_rejects${_name} EXPECT_FAILURE
      COMMAND ${_smorphi} ${_mix} ${_bad}
      EXPECT "^smorphi: error: --mix: ${_message}\n$")
  endforeach()
  # The schedule orders the settings of --mix in DAgger rounds, nothing else.
  decpomdp_add_program_test(smorphi:train_mix_schedule_needs_mix EXPECT_FAILURE
    COMMAND ${_smorphi} train --size 13 --generated --mix-schedule stages --imitate 1 --steps 0
      --out ${CMAKE_CURRENT_BINARY_DIR}/bad
    EXPECT "^smorphi: error: --mix-schedule orders the settings of --mix: give --mix SIZE:ROBOTS,...\n$")
  decpomdp_add_program_test(smorphi:train_mix_schedule_stages_needs_dagger_alone EXPECT_FAILURE
    COMMAND ${_smorphi} train --generated --mix 13:2,16:3 --neighbours 2 --algo ippo --mix-schedule stages --imitate 1
      --steps 512 --out ${CMAKE_CURRENT_BINARY_DIR}/bad
    EXPECT "^smorphi: error: --mix-schedule stages orders DAgger rounds only: give --imitate ROUNDS and --steps 0\n$")
  decpomdp_add_program_test(smorphi:train_mix_rejects_nothing EXPECT_FAILURE
    COMMAND ${_smorphi} train --generated --mix 13:2,16:3 --neighbours 2 --steps 0 --out ${CMAKE_CURRENT_BINARY_DIR}/bad
    EXPECT "^smorphi: error: --mix: has nothing to train: give --imitate ROUNDS, a PPO budget --steps N, or both\n$")
  # A generated map set is exactly three numbers: no empty one before or after a colon.
  foreach(_spec IN ITEMS "13:1001:20:" ":13:1001:20" "13::20")
    string(MAKE_C_IDENTIFIER "${_spec}" _name)
    decpomdp_add_program_test(smorphi:eval_generated_rejects${_name} EXPECT_FAILURE
      COMMAND ${_smorphi} eval --generated ${_spec} --planner greedy --episodes 1 --seed 1
      EXPECT "^smorphi: error: --generated: expected SIZE:FIRST:COUNT \\(e.g. 13:1001:20\\), got '${_spec}'\n$")
  endforeach()
  decpomdp_add_program_test(smorphi:train_teacher_needs_imitate EXPECT_FAILURE
    COMMAND ${_smorphi} train --size 13 --generated --mask --teacher plans --out ${CMAKE_CURRENT_BINARY_DIR}/bad
    EXPECT "^smorphi: error: --teacher labels DAgger rounds: give --imitate ROUNDS\n$")
  decpomdp_add_program_test(smorphi:train_reconfigure_weight_needs_imitate EXPECT_FAILURE
    COMMAND ${_smorphi} train --size 13 --generated --mask --imitate-reconfigure-weight 4
      --out ${CMAKE_CURRENT_BINARY_DIR}/bad
    EXPECT "^smorphi: error: --imitate-reconfigure-weight weighs DAgger rounds: give --imitate ROUNDS\n$")
  decpomdp_add_program_test(smorphi:train_bad_teacher EXPECT_FAILURE
    COMMAND ${_smorphi} train --size 13 --generated --imitate 1 --teacher oracle --out ${CMAKE_CURRENT_BINARY_DIR}/bad
    EXPECT "^smorphi: error: --teacher: [^\n]*oracle")
  decpomdp_add_program_test(smorphi:train_bad_set EXPECT_FAILURE
    COMMAND ${_smorphi} train --size 13 --set rate=1 --out ${CMAKE_CURRENT_BINARY_DIR}/bad
    EXPECT "^smorphi: error: --set rate=1: unknown field 'rate'\n$")
endif()

# The shipped policies: the manifest lists them, each records the world it needs and covers
# a validation map of its size (policies.cmake).
if(TARGET smorphi)
  add_test(NAME smorphi:shipped_policies
    COMMAND ${CMAKE_COMMAND} -DSMORPHI=$<TARGET_FILE:smorphi> -DMAPS=${DECPOMDP_SMORPHI_MAPS_DIR}
      -DPOLICIES=${PROJECT_SOURCE_DIR}/plugins/smorphi/policies -P ${CMAKE_CURRENT_SOURCE_DIR}/policies.cmake)
endif()
