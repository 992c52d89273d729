decpomdp_add_tests(value_tests SOURCES test_mixer.cpp test_replay.cpp test_value.cpp)
target_include_directories(value_tests PRIVATE ${PROJECT_SOURCE_DIR}/tests/model)
# Learning the QMIX paper's two-step game: seconds in a release build, too slow under the
# sanitizers (so not built there).
if(NOT DECPOMDP_SANITIZE)
  decpomdp_add_tests(value_learning_tests SOURCES test_value_learning.cpp LABELS slow)
  target_include_directories(value_learning_tests PRIVATE ${PROJECT_SOURCE_DIR}/tests/model)
endif()
