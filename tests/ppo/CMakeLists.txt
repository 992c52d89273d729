decpomdp_add_tests(ppo_tests
  SOURCES test_gae.cpp test_losses.cpp test_config.cpp test_actors.cpp test_ppo.cpp test_batches.cpp)
target_include_directories(ppo_tests PRIVATE ${PROJECT_SOURCE_DIR}/examples)
# Replaces the global allocation functions to count them, so it is an executable of its own.
# AddressSanitizer replaces them too (and pairs its own nothrow new with our delete), so the
# count is only taken in builds without it.
if(NOT DECPOMDP_SANITIZE)
  decpomdp_add_tests(ppo_allocation_tests SOURCES test_no_allocation.cpp)
endif()
# Learning within a budget: a few seconds each in a release build, too slow under the
# sanitizers (so not built there).
if(NOT DECPOMDP_SANITIZE)
  decpomdp_add_tests(ppo_learning_tests SOURCES test_learning.cpp LABELS slow)
endif()
