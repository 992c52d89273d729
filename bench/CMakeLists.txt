# Benchmarks: each prints one JSON object; they are built with the project but never timed
# by the tests. Each one is an executable target added below.

add_executable(bench_solve_dpomdp solve_dpomdp.cpp)
target_link_libraries(bench_solve_dpomdp PRIVATE decpomdp::decpomdp decpomdp_program_options)
target_compile_definitions(bench_solve_dpomdp PRIVATE DECPOMDP_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
add_executable(nn_bench nn_bench.cpp)
target_link_libraries(nn_bench PRIVATE decpomdp::decpomdp decpomdp_program_options)

add_executable(train_bench train_bench.cpp)
target_link_libraries(train_bench PRIVATE decpomdp::smorphi decpomdp_program_options)
target_include_directories(train_bench PRIVATE ${PROJECT_SOURCE_DIR}/examples ${PROJECT_SOURCE_DIR}/tests/ppo)
target_compile_definitions(train_bench PRIVATE DECPOMDP_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
# A smoke run (not a measurement): the program works and prints its JSON.
add_test(NAME bench:train_bench_runs
  COMMAND train_bench --env goals --iterations 1 --warmup 0 --repeats 1 --set batch_size=64 --set num_envs=2)
set_tests_properties(bench:train_bench_runs PROPERTIES PASS_REGULAR_EXPRESSION "\"env_steps_per_s\":[0-9]")
add_test(NAME bench:train_bench_smorphi_runs
  COMMAND train_bench --env smorphi --iterations 1 --warmup 0 --repeats 1 --set batch_size=256 --set num_envs=2
    --set minibatch_size=128)
set_tests_properties(bench:train_bench_smorphi_runs PROPERTIES PASS_REGULAR_EXPRESSION "\"env\":\"smorphi\".*\"env_steps_per_s\":[0-9]")
add_executable(bench_env env_bench.cpp)
target_link_libraries(bench_env PRIVATE decpomdp::smorphi decpomdp_program_options)
target_compile_definitions(bench_env PRIVATE DECPOMDP_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
add_test(NAME bench:bench_env_next_step_runs COMMAND bench_env --steps 50 --envs 2 --next-step)
set_tests_properties(bench:bench_env_next_step_runs PROPERTIES PASS_REGULAR_EXPRESSION "\"next_step\":true.*\"agent_steps_per_s\":[0-9]")
add_test(NAME bench:bench_env_give_way_runs COMMAND bench_env --steps 50 --envs 2 --give-way)
set_tests_properties(bench:bench_env_give_way_runs PROPERTIES PASS_REGULAR_EXPRESSION "\"give_way\":true.*\"agent_steps_per_s\":[0-9]")
add_test(NAME bench:bench_env_make_way_runs COMMAND bench_env --steps 50 --envs 2 --make-way)
set_tests_properties(bench:bench_env_make_way_runs PROPERTIES PASS_REGULAR_EXPRESSION "\"make_way\":true.*\"agent_steps_per_s\":[0-9]")
