add_executable(custom_algorithm custom_algorithm.cpp)
target_link_libraries(custom_algorithm PRIVATE decpomdp::decpomdp decpomdp_program_options)
target_include_directories(custom_algorithm PRIVATE ${PROJECT_SOURCE_DIR}/examples)
decpomdp_add_program_test(example:custom_algorithm
  COMMAND $<TARGET_FILE:custom_algorithm> --budget 40960 --seeds 3 --output ${CMAKE_CURRENT_BINARY_DIR}/custom_algorithm_run
  EXPECT "timesteps: 40960 per run, 3 seeds\nuntrained: greedy return -?[0-9.]+\nreinforce: greedy return -?[0-9.]+ \\[-?[0-9.]+, -?[0-9.]+\\]\nmappo: greedy return -?[0-9.]+ \\[-?[0-9.]+, -?[0-9.]+\\]\nreinforce learned \\(interval above the untrained return\\): yes\nresumed run matches the uninterrupted one: yes\npolicy file reproduces the evaluation: yes"
)
