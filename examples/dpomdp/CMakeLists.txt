# The dpomdp program: info, solve and evaluate for .dpomdp files, run as tests on the
# project's Dec-Tiger (and on shared benchmark files when DECPOMDP_SHARED_DATA_DIR has them).
find_package(CLI11 2.1 REQUIRED)
add_executable(dpomdp main.cpp train.cpp)
target_link_libraries(dpomdp PRIVATE decpomdp::decpomdp decpomdp_program_options CLI11::CLI11
  $<TARGET_NAME_IF_EXISTS:decpomdp::mpi>)
if(DECPOMDP_BUILD_TOOLS)
  install(TARGETS dpomdp RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
endif()

set(_dpomdp $<TARGET_FILE:dpomdp>)
set(_tiger ${PROJECT_SOURCE_DIR}/tests/model/data/dectiger.dpomdp)

decpomdp_add_program_test(example:dpomdp:info
  COMMAND ${_dpomdp} info ${_tiger}
  EXPECT "agents: 2\nstates: 2\nactions: 3 3\nobservations: 2 2\njoint actions: 9\njoint observations: 4\ndiscount: 1\nvalues: reward\nagent 0: actions listen open-left open-right; observations hear-left hear-right\n")
decpomdp_add_program_test(example:dpomdp:info_json
  COMMAND ${_dpomdp} info ${_tiger} --json
  EXPECT "\"actions\": \\[\n +3,\n +3\n +\\],.*\"joint_observations\": 4,.*\"states\": 2")

# The optimal undiscounted values of MADP's table of optimal values (masplan.org).
foreach(_case "2;-4.000000" "3;5.190812" "4;4.802755")
  list(GET _case 0 _h)
  list(GET _case 1 _value)
  decpomdp_add_program_test(example:dpomdp:solve_exact_h${_h}
    COMMAND ${_dpomdp} solve ${_tiger} --horizon ${_h} --method exact
    EXPECT "method: exact\nhorizon: ${_h}\ndiscount: 1\nvalue: ${_value}\noptimal: yes\n.*policy of agent 0:\nlisten\n")
  decpomdp_add_program_test(example:dpomdp:solve_jesp_h${_h}
    COMMAND ${_dpomdp} solve ${_tiger} --horizon ${_h} --method jesp --restarts 20 --seed 1
    EXPECT "method: jesp\nhorizon: ${_h}\ndiscount: 1\nvalue: ${_value}\n")
endforeach()
decpomdp_add_program_test(example:dpomdp:solve_prints_trees
  COMMAND ${_dpomdp} solve ${_tiger} --horizon 3
  EXPECT "policy of agent 1:\nlisten\n  hear-left -> listen\n    hear-left -> open-right\n    hear-right -> listen\n  hear-right -> listen\n    hear-left -> listen\n    hear-right -> open-left\n$")
decpomdp_add_program_test(example:dpomdp:solve_json
  COMMAND ${_dpomdp} solve ${_tiger} --horizon 2 --json
  EXPECT "\"horizon\": 2,.*\"method\": \"exact\",.*\"policies\": \\[.*\"action\": \"listen\".*\"value\": -4.0")
decpomdp_add_program_test(example:dpomdp:solve_discounted
  COMMAND ${_dpomdp} solve ${_tiger} --horizon 2 --discount 0.5
  EXPECT "discount: 0.5\nvalue: -3.000000\n")
decpomdp_add_program_test(example:dpomdp:evaluate
  COMMAND ${_dpomdp} evaluate ${_tiger} --policy ${CMAKE_CURRENT_SOURCE_DIR}/listen_twice.json --horizon 3
  EXPECT "horizon: 3\ndiscount: 1\nvalue: 5.190812\n")
decpomdp_add_program_test(example:dpomdp:evaluate_shorter
  COMMAND ${_dpomdp} evaluate ${_tiger} --policy ${CMAKE_CURRENT_SOURCE_DIR}/listen_twice.json --horizon 2
  EXPECT "value: -4.000000\n")
foreach(_method exact jesp)
  add_test(NAME example:dpomdp:solve_then_evaluate_${_method}
    COMMAND ${CMAKE_COMMAND} -DDPOMDP=${_dpomdp} -DPROBLEM=${_tiger} -DHORIZON=4 -DMETHOD=${_method}
      -DWORK=${CMAKE_CURRENT_BINARY_DIR}/work -P ${CMAKE_CURRENT_SOURCE_DIR}/solve_then_evaluate.cmake)
endforeach()

# Training on the sampled model: the greedy policy, read back as trees and evaluated
# exactly, comes within 1.0 of the optimum (a gap "0.xxxxxx").
foreach(_algo mappo ippo)
  decpomdp_add_program_test(example:dpomdp:train_${_algo}_h2
    COMMAND ${_dpomdp} train ${_tiger} --horizon 2 --algo ${_algo} --steps 20000 --seed 1
    EXPECT "algorithm: ${_algo}\nmemory: last\nhorizon: 2\n.*value: -[0-9.]+\noptimum: -4.000000\ngap: 0\.[0-9]+\npolicy of agent 0:\n")
endforeach()
decpomdp_add_program_test(example:dpomdp:train_history_h3
  COMMAND ${_dpomdp} train ${_tiger} --horizon 3 --memory history --steps 100000 --seed 1
  EXPECT "memory: history\n.*optimum: 5.190812\ngap: 0\.[0-9]+\n")
decpomdp_add_program_test(example:dpomdp:train_json
  COMMAND ${_dpomdp} train ${_tiger} --horizon 2 --steps 5000 --json --out ${CMAKE_CURRENT_BINARY_DIR}/train_run
  EXPECT "\"gap\": .*\"optimum\": -4.0.*\"policies\": \\[.*\"timesteps\": [0-9]+.*\"value\": ")
# The two-step game of the QMIX paper: the optimum 8 (both agents B, then B in state 2B).
decpomdp_add_program_test(example:dpomdp:solve_two_step
  COMMAND ${_dpomdp} solve ${PROJECT_SOURCE_DIR}/tests/model/data/two_step.dpomdp --horizon 2
  EXPECT "value: 8.000000\noptimal: yes\n.*policy of agent 0:\nB\n  in-2A -> [AB]\n  in-2B -> B\n")

# Value decomposition on the two-step game, trained as in the QMIX paper (uniform
# exploration, feed-forward agents): QMIX's greedy policy is optimal, VDN's earns 7.
set(_two_step ${PROJECT_SOURCE_DIR}/tests/model/data/two_step.dpomdp)
set(_two_step_flags --horizon 2 --steps 24000 --set epsilon_start=1 --set epsilon_finish=1 --set recurrent=0 --set steps=2)
decpomdp_add_program_test(example:dpomdp:train_qmix_two_step
  COMMAND ${_dpomdp} train ${_two_step} --algo qmix ${_two_step_flags}
  EXPECT "algorithm: qmix\n.*value: 8.000000\noptimum: 8.000000\ngap: 0.000000\n")
# Dec-Tiger at horizon 3 with observation histories: VDN with feed-forward agents and one
# episode per environment between gradient steps reaches the optimum (docs/dpomdp.md).
decpomdp_add_program_test(example:dpomdp:train_vdn_dectiger
  COMMAND ${_dpomdp} train ${PROJECT_SOURCE_DIR}/tests/model/data/dectiger.dpomdp --horizon 3 --memory history
    --algo vdn --steps 400000 --set recurrent=0 --set steps=3 --seed 2
  EXPECT "algorithm: vdn\n.*value: 5.190812\noptimum: 5.190812\ngap: 0.000000\n")
decpomdp_add_program_test(example:dpomdp:compare_value_two_step
  COMMAND ${_dpomdp} compare ${_two_step} --algos qmix,vdn --seeds 3 ${_two_step_flags}
    --out ${CMAKE_CURRENT_BINARY_DIR}/compare_two_step
  EXPECT "\\| qmix \\| 3 \\| 8.00 \\[8.00, 8.00\\] \\|[^\n]*\n\\| vdn \\| 3 \\| 7.00 \\[7.00, 7.00\\] \\|[^\n]*\n\\| optimum \\| 3 \\| 8.00 ")

# Comparing algorithms over seeds: one row per algorithm with intervals, the optimum as a
# row of its own, and the files of the comparison.
decpomdp_add_program_test(example:dpomdp:compare
  COMMAND ${_dpomdp} compare ${_tiger} --horizon 2 --algos mappo,ippo --seeds 2 --steps 20000
    --out ${CMAKE_CURRENT_BINARY_DIR}/compare_run
  EXPECT "\\| mappo \\| 2 \\| -[0-9.]+ \\[-[0-9.]+, -[0-9.]+\\] \\|[^\n]*\n\\| ippo \\| 2 \\|[^\n]*\n\\| optimum \\| 2 \\| -4.00 \\[-4.00, -4.00\\] \\| -4.00 \\[-4.00, -4.00\\] \\| 100.00 [^\n]*\noptimum: -4.000000\nfiles: [^\n]*compare.json, [^\n]*marl_eval.json, [^\n]*curves.svg, [^\n]*table.md\n")
decpomdp_add_program_test(example:dpomdp:error_compare_algo EXPECT_FAILURE
  COMMAND ${_dpomdp} compare ${_tiger} --horizon 2 --algos mappo,qtran --out ${CMAKE_CURRENT_BINARY_DIR}/compare_bad
  EXPECT "^dpomdp: [^\n]*qtran[^\n]*\n$")
decpomdp_add_program_test(example:dpomdp:error_train_set EXPECT_FAILURE
  COMMAND ${_dpomdp} train ${_tiger} --horizon 2 --set learning_rate=1
  EXPECT "^dpomdp: --set learning_rate=1: unknown field 'learning_rate'\n$")
decpomdp_add_program_test(example:dpomdp:error_train_set_value EXPECT_FAILURE
  COMMAND ${_dpomdp} train ${_tiger} --horizon 2 --set epochs=many
  EXPECT "^dpomdp: --set epochs=many: [^\n]*epochs[^\n]*\n$")
decpomdp_add_program_test(example:dpomdp:error_train_memory EXPECT_FAILURE
  COMMAND ${_dpomdp} train ${_tiger} --horizon 2 --memory all
  EXPECT "^dpomdp: [^\n]*all[^\n]*\n$")

# Errors: one line starting with "dpomdp: ", and a non-zero exit status.
file(WRITE ${CMAKE_CURRENT_BINARY_DIR}/bad_row.dpomdp
  "agents: 2\ndiscount: 1\nvalues: reward\nstates: a b\nstart: a\nactions:\nx y\nx y\nobservations:\n1\n1\n"
  "T: * :\nidentity\nT: x y : b :\n0.5 0.4\nO: * :\nuniform\n")
set(_one_line "^dpomdp: [^\n]+\n$")
decpomdp_add_program_test(example:dpomdp:error_missing_file EXPECT_FAILURE
  COMMAND ${_dpomdp} info ${CMAKE_CURRENT_BINARY_DIR}/missing.dpomdp
  EXPECT "^dpomdp: [^\n]*missing.dpomdp: cannot open the file\n$")
decpomdp_add_program_test(example:dpomdp:error_row_sum EXPECT_FAILURE
  COMMAND ${_dpomdp} solve ${CMAKE_CURRENT_BINARY_DIR}/bad_row.dpomdp --horizon 2
  EXPECT "^dpomdp: [^\n]*bad_row.dpomdp:14:1: T\\(\\. \\| state 'b', joint action 'x y'\\) sums to 0.9, expected 1[^\n]*\n$")
decpomdp_add_program_test(example:dpomdp:error_no_horizon EXPECT_FAILURE
  COMMAND ${_dpomdp} solve ${_tiger}
  EXPECT "^dpomdp: [^\n]*--horizon[^\n]*\n$")
decpomdp_add_program_test(example:dpomdp:error_zero_horizon EXPECT_FAILURE
  COMMAND ${_dpomdp} solve ${_tiger} --horizon 0
  EXPECT "${_one_line}")
decpomdp_add_program_test(example:dpomdp:error_method EXPECT_FAILURE
  COMMAND ${_dpomdp} solve ${_tiger} --horizon 2 --method greedy
  EXPECT "^dpomdp: [^\n]*greedy[^\n]*\n$")
decpomdp_add_program_test(example:dpomdp:error_discount EXPECT_FAILURE
  COMMAND ${_dpomdp} evaluate ${_tiger} --policy x.json --horizon 2 --discount 2
  EXPECT "${_one_line}")
decpomdp_add_program_test(example:dpomdp:error_no_subcommand EXPECT_FAILURE
  COMMAND ${_dpomdp}
  EXPECT "${_one_line}")
decpomdp_add_program_test(example:dpomdp:error_missing_policy EXPECT_FAILURE
  COMMAND ${_dpomdp} evaluate ${_tiger} --policy ${CMAKE_CURRENT_BINARY_DIR}/none.json --horizon 2
  EXPECT "^dpomdp: [^\n]*none.json: cannot open the policy file\n$")
decpomdp_add_program_test(example:dpomdp:error_policy_too_shallow EXPECT_FAILURE
  COMMAND ${_dpomdp} evaluate ${_tiger} --policy ${CMAKE_CURRENT_SOURCE_DIR}/listen_twice.json --horizon 4
  EXPECT "^dpomdp: [^\n]*listen_twice.json: policies\\[0\\].next.hear-left.next.hear-left: missing \"next\"[^\n]*\n$")
decpomdp_add_program_test(example:dpomdp:error_policy_not_json EXPECT_FAILURE
  COMMAND ${_dpomdp} evaluate ${_tiger} --policy ${CMAKE_CURRENT_BINARY_DIR}/bad_row.dpomdp --horizon 2
  EXPECT "^dpomdp: [^\n]*bad_row.dpomdp: not valid JSON[^\n]*\n$")
decpomdp_add_program_test(example:dpomdp:help
  COMMAND ${_dpomdp} solve --help
  EXPECT "--horizon.*--method.*--restarts.*--discount.*--json")

# Published optimal values of shared benchmark problems (undiscounted), when present.
set(_shared ${DECPOMDP_SHARED_DATA_DIR}/dpomdp)
if(EXISTS ${_shared}/broadcastChannel.dpomdp AND EXISTS ${_shared}/GridSmall.dpomdp)
  decpomdp_add_program_test(example:dpomdp:shared_broadcast_h3
    COMMAND ${_dpomdp} solve ${_shared}/broadcastChannel.dpomdp --horizon 3 --discount 1
    EXPECT "value: 2.990000\noptimal: yes\n")
  decpomdp_add_program_test(example:dpomdp:shared_gridsmall_h3
    COMMAND ${_dpomdp} solve ${_shared}/GridSmall.dpomdp --horizon 3 --discount 1
    EXPECT "value: 1.550444\noptimal: yes\n")
endif()
