decpomdp_add_tests(distributed_tests SOURCES test_group.cpp test_spread.cpp)
target_include_directories(distributed_tests PRIVATE ${PROJECT_SOURCE_DIR}/tests/ppo ${PROJECT_SOURCE_DIR}/tests/train
                           ${PROJECT_SOURCE_DIR}/examples)
