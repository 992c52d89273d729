decpomdp_add_tests(train_tests SOURCES test_trainer.cpp test_policy.cpp test_log.cpp test_curves.cpp test_compare.cpp test_imitation.cpp test_crash.cpp)
target_include_directories(train_tests PRIVATE ${PROJECT_SOURCE_DIR}/tests/ppo ${PROJECT_SOURCE_DIR}/examples)
