# The Smorphi plugin: its rules, maps, world, baselines, traces and the `smorphi` program.
decpomdp_add_tests(smorphi_tests
  SOURCES test_rules.cpp test_knowledge.cpp test_maps.cpp test_world.cpp test_shapes.cpp test_replay.cpp test_greedy.cpp
  LIBS decpomdp::smorphi)
# Many episodes per map: too slow under the sanitizers (so not built there).
if(NOT DECPOMDP_SANITIZE)
  decpomdp_add_tests(smorphi_slow_tests
    SOURCES test_greedy_slow.cpp
    LIBS decpomdp::smorphi
    LABELS slow)
  # DAgger from the planner trains networks: Eigen-heavy, so it runs in the release build
  # with the other learning suites.
  decpomdp_add_tests(smorphi_learning_tests
    SOURCES test_imitation.cpp
    LIBS decpomdp::smorphi)
endif()

if(NOT TARGET smorphi)
  return()
endif()
set(_smorphi $<TARGET_FILE:smorphi>)
set(_maps ${PROJECT_SOURCE_DIR}/plugins/smorphi/maps)
set(_number "-?[0-9][0-9.e+-]*")

decpomdp_add_program_test(smorphi_cli:maps_check_json
  COMMAND ${_smorphi} maps check ${_maps}/train/13_1.map --json
  EXPECT "^\\{\"width\":13,\"height\":13,\"free\":147,\"coverable\":147,\"narrow\":1,\"o_only_coverage\":${_number},\"i_only_coverage\":${_number},\"reconfigurable_coverage\":100\\.0")
decpomdp_add_program_test(smorphi_cli:maps_check_text
  COMMAND ${_smorphi} maps check ${_maps}/test/20_1.map
  EXPECT "width 20\nheight 20\nfree [0-9]+\ncoverable [0-9]+\nnarrow [0-9]+\no_only_coverage ${_number}\ni_only_coverage ${_number}\nreconfigurable_coverage 100.00")
decpomdp_add_program_test(smorphi_cli:maps_check_missing_file EXPECT_FAILURE
  COMMAND ${_smorphi} maps check ${_maps}/no_such.map
  EXPECT "^smorphi: error: [^\n]*no_such.map: cannot read the map file[^\n]*\n$")
decpomdp_add_program_test(smorphi_cli:maps_check_malformed_file EXPECT_FAILURE
  COMMAND ${_smorphi} maps check ${CMAKE_CURRENT_SOURCE_DIR}/CMakeLists.txt
  EXPECT "^smorphi: error: [^\n]*CMakeLists.txt:1:2: unknown map character [^\n]*\n$")
decpomdp_add_program_test(smorphi_cli:maps_generate
  COMMAND ${_smorphi} maps generate --size 16 --seed 4 --out ${CMAKE_CURRENT_BINARY_DIR}/generated_16.map
  EXPECT "wrote [^\n]*generated_16.map: 16x16")
decpomdp_add_program_test(smorphi_cli:maps_generate_bad_size EXPECT_FAILURE
  COMMAND ${_smorphi} maps generate --size 5 --seed 4 --out ${CMAKE_CURRENT_BINARY_DIR}/bad.map
  EXPECT "^smorphi: error: --size: Value 5 not in range 11 to 64 \\(see --help\\)\n$")
decpomdp_add_program_test(smorphi_cli:eval_greedy_json
  COMMAND ${_smorphi} eval --map ${_maps}/train/13_1.map --agents 2 --planner greedy --episodes 2 --seed 1 --json
  EXPECT "\"episodes\":\\[\\{\"steps\":[0-9]+,\"coverage\":100\\.0,\"return\":${_number},\"terminated\":true,\"reconfigurations\":[0-9]+\\},\\{[^]]*\\],\"mean_coverage\":100\\.0,\"mean_steps\":${_number},\"success_rate\":1\\.0,\"mean_return\":${_number},\"mean_reconfigurations\":${_number}\\}")
decpomdp_add_program_test(smorphi_cli:eval_plan_json
  COMMAND ${_smorphi} eval --map ${_maps}/test/13_2.map --agents 2 --planner plan --mask --next-step --share-shapes
    --give-way --make-way --episodes 2 --seed 1 --json
  EXPECT "\"planner\":\"plan\",.*\"success_rate\":")
decpomdp_add_program_test(smorphi_cli:eval_plan_needs_the_plans EXPECT_FAILURE
  COMMAND ${_smorphi} eval --map ${_maps}/test/13_2.map --agents 2 --planner plan --episodes 1 --seed 1
  EXPECT "^smorphi: error: --planner: the planner 'plan' follows the robots' next-step plans, so it needs --next-step\n$")
decpomdp_add_program_test(smorphi_cli:eval_random_fixed_shapes
  COMMAND ${_smorphi} eval --map ${_maps}/compare/13_1.map --agents 2 --planner random --fixed-shapes O,I --dynamic 3
    --episodes 2 --seed 2 --max-steps 200
  EXPECT "episode 0: steps 200, coverage [0-9.]+ %, return ${_number}, truncated\nepisode 1: [^\n]*\nmean_coverage [0-9.]+\nmean_steps 200.00\nsuccess_rate 0.000")
decpomdp_add_program_test(smorphi_cli:eval_show
  COMMAND ${_smorphi} eval --map ${_maps}/train/13_2.map --agents 2 --planner greedy --episodes 1 --seed 3 --show
  EXPECT "t=0 coverage [0-9.]+ %\n[#. *A-Za-z]+\n.*t=1 coverage")
decpomdp_add_program_test(smorphi_cli:eval_trace
  COMMAND ${_smorphi} eval --map ${_maps}/train/13_3.map --agents 2 --planner greedy --episodes 2 --seed 4
    --trace ${CMAKE_CURRENT_BINARY_DIR}/cli_trace.jsonl
  EXPECT "success_rate 1.000")
decpomdp_add_program_test(smorphi_cli:render
  COMMAND ${_smorphi} render --trace ${CMAKE_CURRENT_BINARY_DIR}/cli_trace-1.jsonl --out ${CMAKE_CURRENT_BINARY_DIR}/cli_trace.svg
  EXPECT "wrote [^\n]*cli_trace.svg")
set_tests_properties(smorphi_cli:eval_trace PROPERTIES FIXTURES_SETUP smorphi_trace)
set_tests_properties(smorphi_cli:render PROPERTIES FIXTURES_REQUIRED smorphi_trace)
decpomdp_add_program_test(smorphi_cli:render_bad_trace EXPECT_FAILURE
  COMMAND ${_smorphi} render --trace ${_maps}/manifest.txt --out ${CMAKE_CURRENT_BINARY_DIR}/bad.svg
  EXPECT "^smorphi: error: [^\n]*manifest.txt:1: not valid JSON[^\n]*\n$")
foreach(_bad IN ITEMS "--agents;0" "--planner;best" "--episodes;0" "--seed;-1" "--fixed-shapes;O" "--fixed-shapes;O,X"
                      "--dynamic;1000" "--agents;40")
  list(GET _bad 0 _option)
  list(GET _bad 1 _value)
  set(_args --map ${_maps}/train/13_1.map --agents 2 --planner greedy --episodes 1 --seed 1)
  list(FIND _args ${_option} _at)
  if(_at GREATER -1)
    math(EXPR _value_at "${_at} + 1")
    list(REMOVE_AT _args ${_value_at})
    list(INSERT _args ${_value_at} ${_value})
  else()
    list(APPEND _args ${_option} ${_value})
  endif()
  string(MAKE_C_IDENTIFIER "${_option}_${_value}" _name)
  decpomdp_add_program_test(smorphi_cli:eval_rejects${_name} EXPECT_FAILURE
    COMMAND ${_smorphi} eval ${_args}
    EXPECT "^smorphi: error: [^\n]*\n$")
endforeach()
decpomdp_add_program_test(smorphi_cli:no_subcommand EXPECT_FAILURE COMMAND ${_smorphi} EXPECT "^smorphi: error: ")
decpomdp_add_program_test(smorphi_cli:help COMMAND ${_smorphi} eval --help EXPECT "--planner")

# Shape sets (--shapes FILE): the map checker and eval with the seven tetrominoes, fixed
# robots of any shape of the set, and a bad file refused with its line and column or field.
set(_shapes ${PROJECT_SOURCE_DIR}/plugins/smorphi/shapes)
decpomdp_add_program_test(smorphi_cli:maps_check_tetrominoes
  COMMAND ${_smorphi} maps check ${_maps}/test/13_1.map --shapes ${_shapes}/tetrominoes.json
  EXPECT "\no_only_coverage ${_number}\ni_only_coverage ${_number}\nj_only_coverage ${_number}\nl_only_coverage ${_number}\nt_only_coverage ${_number}\ns_only_coverage ${_number}\nz_only_coverage ${_number}\nreconfigurable_coverage 100.00\n.*fixed_team_coverage ${_number}\no_only_cells [0-9]+\ni_only_cells [0-9]+\n")
decpomdp_add_program_test(smorphi_cli:eval_greedy_tetrominoes
  COMMAND ${_smorphi} eval --map ${_maps}/test/13_1.map --agents 2 --planner greedy --shapes ${_shapes}/tetrominoes.json
    --episodes 2 --seed 1
  EXPECT "success_rate 1.000")
decpomdp_add_program_test(smorphi_cli:eval_fixed_tetrominoes
  COMMAND ${_smorphi} eval --map ${_maps}/test/13_1.map --agents 2 --planner random --shapes ${_shapes}/tetrominoes.json
    --fixed-shapes S,Z --episodes 1 --seed 1 --max-steps 20
  EXPECT "mean_steps 20.00")
decpomdp_add_program_test(smorphi_cli:eval_rejects_unknown_shape EXPECT_FAILURE
  COMMAND ${_smorphi} eval --map ${_maps}/test/13_1.map --agents 2 --planner random --fixed-shapes S,Z --episodes 1 --seed 1
  EXPECT "^smorphi: error: --fixed-shapes: unknown shape 'S' \\(the shapes are O, I; - for a reconfigurable robot; --shapes FILE for others\\)\n$")
decpomdp_add_program_test(smorphi_cli:eval_rejects_bad_shape_file EXPECT_FAILURE
  COMMAND ${_smorphi} eval --map ${_maps}/test/13_1.map --agents 2 --planner random --shapes ${_maps}/manifest.txt
    --episodes 1 --seed 1
  EXPECT "^smorphi: error: [^\n]*manifest.txt:1:[0-9]+: not valid JSON[^\n]*\n$")
decpomdp_add_program_test(smorphi_cli:maps_check_rejects_missing_shape_file EXPECT_FAILURE
  COMMAND ${_smorphi} maps check ${_maps}/test/13_1.map --shapes ${_shapes}/none.json
  EXPECT "^smorphi: error: [^\n]*none.json: cannot open the shape file\n$")
