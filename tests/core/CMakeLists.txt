decpomdp_add_tests(core_tests
  SOURCES test_random.cpp test_thread_pool.cpp test_reward.cpp test_compose.cpp test_env.cpp test_vector_env.cpp test_stats.cpp)
target_include_directories(core_tests PRIVATE ${PROJECT_SOURCE_DIR}/examples)
